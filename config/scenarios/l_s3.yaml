# Persson §6.6.3, Figs 6.27-6.28: base run of the initial-position-error sweep
# (motor_drive_sweep capture). Sensored L-S1 trajectory; the EKF starts with
# run.estimate_offset added to its position. Thesis: capture within 10 ms for
# |error| < 75 deg el (6.7 mm); larger errors end on 3 other solutions.
motor_file: etel_ild06_030.yaml
run:
  name: L-S3
  description: EKF capture of an initial position error on the L-S1 trajectory
  duration: 0.1
  seed: 13
  x0: 0.03
  estimate_offset: 0.004
reference:
  kind: step
  positions: [0.03, 0.13]
  t_start: 0.0
controller:
  i_max: 3.5
  feedback: encoder
