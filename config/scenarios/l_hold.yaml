# Persson §6.5.4, Figs 6.21-6.22: braking to a halt with the d-axis locking rule
# i_d = max(0, 1.5 - |i_q|) (6.46) near the target, then holding. Thesis: no jump in phase
# current when i_d switches on, 1.5 A of d-current at rest; standstill precision < 0.2 mm.
motor_file: etel_ild06_030.yaml
run:
  name: L-hold
  description: sensorless step 30 -> 80 mm, then holding with the d-axis locking current
  duration: 0.3
  seed: 24
  x0: 0.03
reference:
  kind: step
  positions: [0.03, 0.08]
  t_start: 0.0
controller:
  hold_current: 1.5
