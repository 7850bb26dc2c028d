# Persson §7.6.2, Fig. 7.8 (H2): speed tracking. The stepper runs up to 500 rpm, then the
# reference steps 500.0 -> 550.0 rpm at 0.15 s. Thesis: the new speed within 30 ms, final
# precision +-0.1 rpm.
motor_file: sonceboz_6600_20.yaml
run:
  name: H2
  description: HSM speed step 500 -> 550 rpm, sensorless
  duration: 0.35
  seed: 72
  x0: 0.0
sensor: {encoder_resolution: 0.0}
controller: {design: pi_speed, i_max: 4.0}
reference:
  kind: step
  positions: [52.360, 57.596]     # rad/s: 500.0 and 550.0 rpm
  t_start: 0.15
