# Issue 8: L-E2's steps for 10 s while the winding heats from 20 degC to about 120 degC
# (R x 1.39). The thermal constants are accelerated so that 10 s give the heating of a long
# duty cycle (C = 4 J/K, R_th = 10 K/W: tau = 40 s; the real ETEL's is minutes); run it
# with --profile real_motor for the rest of the real motor (dead time, sensor errors, spread).
motor_file: etel_ild06_030.yaml
run:
  name: L-E2-heating
  description: steps 30 <-> 80 mm every 0.1 s for 10 s, winding 20 -> ~120 degC
  duration: 10.0
  seed: 2
  x0: 0.03
reference:
  kind: multi_step
  positions: [0.03, 0.08]
  period: 0.1
controller:
  i_max: 4.0
plant:
  R: 1.0
  thermal:
    enabled: true
    T_initial: 20.0
    T_ambient: 20.0
    heat_capacity: 4.0
    thermal_resistance: 10.0
