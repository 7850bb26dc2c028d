# Beyond the thesis (issue 8): the 30 -> 50 mm step of l_hold_load against 10 N of dry
# friction that sticks (Karnopp), told to the drive, then held 1.9 s. The EKF has no dry
# friction (Persson (6.21)), so its load estimate carries it while the glider moves and the
# feed-forward pushes it; at rest the hold leaves it out of the frozen force and dithers
# against it, so that a glider stuck off the field's well slides into it
# (core.control.field_hold). --set controller.field_hold.dither=0 holds without the dither.
motor_file: etel_ild06_030.yaml
run:
  name: L-hold-friction
  description: sensorless step 30 -> 50 mm against 10 N of sticking friction, held 1.9 s
  duration: 2.0
  seed: 2
  x0: 0.03
reference:
  kind: step
  positions: [0.03, 0.05]
load:
  coulomb: 10.0
  stiction: true
controller:
  i_max: 4.0
  load_feedforward: true
  field_hold:
    enabled: true
    friction: 10.0   # N: the axis's dry friction as the drive knows it
    dither_current: 3.5   # A: the well 2.3 x stiffer while the dither runs
# On the real motor, the identification's turn (as in l_hold_load): the current sensors'
# gain error, which at rest reads as a creep of the estimate (core.control.identification).
startup:
  bridge_identification_turn: 90.0
  bridge_identification_turn_current: 4.0
