# Persson §6.7.1, Fig. 6.29: sensorless step from 140 mm to 80 mm, current limit 4 A,
# bus 80 V, EKF with the optimised R1/R2. Thesis: target after 0.1 s, final error 0.3 mm,
# currents saturate at 4 A, voltages within ~+-25 V, peak speed 1.6 m/s (negative).
motor_file: etel_ild06_030.yaml
run:
  name: L-E1
  description: sensorless step 140 -> 80 mm
  duration: 0.15
  seed: 21
  x0: 0.14
reference:
  kind: step
  positions: [0.14, 0.08]
  t_start: 0.0
