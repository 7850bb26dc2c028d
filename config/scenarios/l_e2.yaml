# Persson §6.7.2, Fig. 6.30 ("multiple steps"): sensorless, reference toggles every 0.1 s
# between 30 and 80 mm. Thesis: final error <= 1 mm, peak speed 1.4 m/s, currents 4 A,
# voltages about +-25 V.
motor_file: etel_ild06_030.yaml
run:
  name: L-E2
  description: sensorless multiple steps 30 <-> 80 mm every 0.1 s
  duration: 0.6
  seed: 2
  x0: 0.03
reference:
  kind: multi_step
  positions: [0.03, 0.08]
  period: 0.1
controller:
  i_max: 4.0
