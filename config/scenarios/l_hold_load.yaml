# Beyond the thesis (issue 8): a 30 -> 50 mm step against a spring that pushes 20 N at
# 50 mm, then 1.9 s of holding with the EKF's load estimate fed forward. At rest the EMF
# carries no position (Persson §4.10), so the sensorless estimate drifts while it holds:
# once settled, the drive holds on a current vector fixed in the stator frame instead.
motor_file: etel_ild06_030.yaml
run:
  name: L-hold-load
  description: sensorless step 30 -> 50 mm against a 20 N spring, held 1.9 s
  duration: 2.0
  seed: 2
  x0: 0.03
reference:
  kind: step
  positions: [0.03, 0.05]
load:
  spring_k: 1000.0
  spring_x0: 0.03
controller:
  i_max: 4.0
  load_feedforward: true
  field_hold:
    enabled: true    # at rest, hold on a stator-fixed current vector (core.control.field_hold)
    dither_current: 3.5   # A: the well 2.3 x stiffer while a dither runs (a friction known)
# On the real motor (whose profile runs the power-on identification), the identification's
# staircase turns its frame a quarter period out and back at 4 A: the current sensors' gain
# error, which at rest reads as a creep of the estimate (core.control.identification).
# The exact model has no identification, so no turn.
startup:
  bridge_identification_turn: 90.0
  bridge_identification_turn_current: 4.0
