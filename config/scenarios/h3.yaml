# Persson §7.6.3, Figs 7.9-7.11 (H3): load disturbance at about 1000 rpm, configuration (a).
# At 0.087 s the DC motor's load rises to a 0.45 N m peak in < 0.5 ms, then settles just
# below 0.3 N m (30 % of the holding torque). Thesis: angle error <= 35 deg el, the speed
# dips to 780 rpm and is back in < 120 ms, the load estimate converges to the applied load.
motor_file: sonceboz_6600_20.yaml
run:
  name: H3
  description: HSM at 1000 rpm, load step 0.45 N m peak then 0.29 N m at 0.087 s
  duration: 0.3
  seed: 73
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
  positions: [0.0, 104.72]        # rad/s: 0 -> 1000 rpm at t = 0
  t_start: 0.0
load:
  step_time: 0.087     # s
  step_peak: 0.45      # N m, reached after step_rise
  step_rise: 0.4e-3    # s (< 0.5 ms)
  step_level: 0.29     # N m ("just below 0.3")
  step_decay: 2.0e-3   # s, peak -> level (the figure's shape; not given)
