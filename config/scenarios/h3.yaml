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
sensor: {encoder_resolution: 0.0}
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
