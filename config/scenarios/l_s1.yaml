# Persson §6.6.1, Figs 6.23-6.24: the control loop alone, sensored (encoder feedback), on a
# 100 mm step from 30 to 130 mm, current limit 3.5 A. The EKF runs in parallel (not used).
# Thesis: near bang-bang, accel -> decel switch at t ~ 0.045 s, speed peak ~ 2 m/s,
# |i| <= 3.5 A, phase voltages within +-30 V, settled by ~0.15 s.
motor_file: etel_ild06_030.yaml
run:
  name: L-S1
  description: sensored LQ position control, 30 -> 130 mm step, i_max 3.5 A
  duration: 0.2
  seed: 11
  x0: 0.03
reference:
  kind: step
  positions: [0.03, 0.13]
  t_start: 0.0
controller:
  i_max: 3.5
  feedback: encoder
