# Beyond the thesis (issue 8): the one setting that holds every load of the holding sweep
# within 0.3 mm on both profiles (README "Holding"), against its hardest row: the 30 -> 50 mm
# step into the 0/25/15/30 N force table with 3 N of Coulomb friction the drive is not told,
# held 1.9 s. The start-up's friction run finds the friction (core.friction_identification),
# the EKF's load walk is fast while the glider moves (ekf.load_walk_moving), and the field
# hold is on a 3.5 A well, leaving out the friction the load estimate still carries
# (core.control.field_hold). The cost: 3.1 x the copper losses of the 1.5 A hold at rest, and
# 1.3 s and 20 mm out and back at start-up.
motor_file: etel_ild06_030.yaml
run:
  name: L-hold-any-load
  description: one setting, step 30 -> 50 mm into a force table + 3 N untold friction
  duration: 2.0
  seed: 2
  x0: 0.03
reference:
  kind: step
  positions: [0.03, 0.05]
load:
  table_position: [0.03, 0.04, 0.05, 0.06]
  table_force: [0.0, 25.0, 15.0, 30.0]
  coulomb: 3.0
ekf:
  load_walk_moving: 100.0   # N^2 per sample while moving, Persson's 10 at rest (core.ekf)
controller:
  i_max: 4.0
  load_feedforward: true
  field_hold:
    enabled: true
    current: 3.5          # A: the well 2.3 x stiffer than Persson's 1.5 A (6.46)
startup:
  friction_identification: 0.02   # m: out and back at 0.1 and 0.05 m/s after the homing
  # on the real motor, the identification's turn (as in l_hold_load)
  bridge_identification_turn: 90.0
  bridge_identification_turn_current: 4.0
