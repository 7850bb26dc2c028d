# Beyond the thesis (issue 8): a 30 -> 50 mm step into a position-dependent load of a
# made-up shape (a force table, linear between points) plus Coulomb friction, held 0.3 s.
# Persson's LQ has no integrator: alone it stops F / (3/2 K_m K_r) short; with
# controller.load_feedforward the EKF's load estimate is fed forward.
motor_file: etel_ild06_030.yaml
run:
  name: L-table-load
  description: sensorless step 30 -> 50 mm against a 0/25/15/30 N table load and 3 N Coulomb
  duration: 0.4
  seed: 2
  x0: 0.03
reference:
  kind: step
  positions: [0.03, 0.05]
load:
  table_position: [0.03, 0.04, 0.05, 0.06]
  table_force: [0.0, 25.0, 15.0, 30.0]
  coulomb: 3.0
controller:
  i_max: 4.0
# On the real motor (whose profile runs the power-on identification), the identification's
# staircase turns its frame a quarter period out and back at 4 A: the current sensors' gain
# error, which at rest reads as a creep of the estimate (core.control.identification).
# The exact model has no identification, so no turn.
startup:
  bridge_identification_turn: 90.0
  bridge_identification_turn_current: 4.0
