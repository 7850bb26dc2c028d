# Persson §7.6.6, Figs 7.14-7.15 (H6): efficiency against the commutation angle psi. The
# stepper of configuration (a) turns a short-circuited DC motor (a load torque proportional
# to speed), the speed PI holds 1000 rpm, and psi splits the current, i_d = |i| sin psi.
# Thesis: the least power and the best efficiency near psi = -60 deg el, about +10 % over
# psi = 0. Iron losses make it: the model (7.1)-(7.5) has none, the plant here has an
# iron-loss resistance across each winding (plant.core_loss_resistance). Neither the load
# nor R_c is in the thesis (assumptions, README "H6"). `motor_drive_sweep efficiency` runs
# psi from -90 to +50 deg el at 500 and 1000 rpm.
motor_file: sonceboz_6600_20.yaml
run:
  name: H6
  description: HSM at 1000 rpm into a short-circuited DC motor, efficiency at one psi
  duration: 0.6
  seed: 76
  x0: 0.0
sensor: {encoder_resolution: 0.0}
controller:
  design: pi_speed
  i_max: 4.0
  speed: {psi: 0.0}
reference:
  kind: step
  positions: [0.0, 104.72]     # rad/s: 0 -> 1000 rpm
  t_start: 0.0
load:
  viscous: 4.8e-4              # N m s/rad: 0.05 N m and 5.3 W at 1000 rpm (assumed)
plant:
  core_loss_resistance: 25.0   # ohm: about 7 W of iron loss at 1000 rpm, psi = 0 (assumed)
