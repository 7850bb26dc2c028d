# Persson §7.6.1, Figs 7.6-7.7 (H1): sensorless start-up of the hybrid stepper, the speed
# reference steps 0 -> 1000 rpm (104.72 rad/s) at t = 0. Thesis: current at its 4 A limit
# while accelerating, i_d ~ 0 after the first 20 ms, 1000 rpm within the 0.12 s window.
# The start angle comes from the current pulses of §5.3 (S-HSM2 table), as in the thesis.
motor_file: sonceboz_6600_20.yaml
run:
  name: H1
  description: HSM start-up 0 -> 1000 rpm, speed PI cascade of Table 7.2, sensorless
  duration: 0.12
  seed: 71
  x0: 0.0
sensor:
  encoder_resolution: 0.0     # rad: the reference encoder of configuration (a), exact here
controller:
  design: pi_speed
  i_max: 4.0                 # A (§7.6.1)
reference:
  kind: step
  positions: [0.0, 104.72]   # rad/s: 0 -> 1000 rpm
  t_start: 0.0
startup:
  method: pulses
