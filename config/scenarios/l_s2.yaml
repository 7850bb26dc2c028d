# Persson §6.6.2, Figs 6.25-6.26: L-S1 with the EKF running in parallel on the exact model.
# Thesis: maximum position estimation error < 0.6 deg el (0.053 mm; the thesis's "0.1 mm"
# is an erratum, digest §10 item 14). Measurement noise on (0.05 A per phase).
motor_file: etel_ild06_030.yaml
run:
  name: L-S2
  description: EKF in parallel with sensored control, 30 -> 130 mm step
  duration: 0.2
  seed: 12
  x0: 0.03
reference:
  kind: step
  positions: [0.03, 0.13]
  t_start: 0.0
controller:
  i_max: 3.5
  feedback: encoder
