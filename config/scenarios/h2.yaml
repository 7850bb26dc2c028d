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
inverter: {T_s: 40.0e-6, u_dc: 40.0}
sensor: {encoder_resolution: 0.0}
ekf:
  R1: [15.0, 15.0, 1.0e-4, 1.0e-5, 1.0e-6]     # Persson §7.4.2
  R2: [0.05, 0.05]
monitor:
  v_max: 500.0               # rad/s (4800 rpm): beyond it the estimate is not physical
  observable_speed: 3.0      # rad/s (30 rpm, the thesis's low-speed limit, §7.7)
  # the H3 load step lifts the filtered innovation to 0.54 A while the estimate rides it
  # out (0.07 A in H1/H2); the linear motor's 0.5 A would declare a loss there
  innovation_max: 1.0
controller: {design: pi_speed, i_max: 4.0}
reference:
  kind: step
  positions: [52.360, 57.596]     # rad/s: 500.0 and 550.0 rpm
  t_start: 0.15
