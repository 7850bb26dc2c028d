# Persson §6.7.3, Figs 6.31-6.33: L-E2 with an unknown spring that always pulls towards
# -x, 7 N at 30 mm to 17 N at 80 mm (digest law F = 7 + 200 (x - 0.03) N). The EKF
# estimates it as its load state. Thesis: final errors ~1 mm at 30 mm and ~4 mm at 80 mm
# (EKF bias + static error of the integrator-free LQ), peak speeds 1.2 (+x) / 1.4 (-x) m/s.
motor_file: etel_ild06_030.yaml
run:
  name: L-E3
  description: sensorless multiple steps with a -7..-17 N spring load
  duration: 0.6
  seed: 23
  x0: 0.03
reference:
  kind: multi_step
  positions: [0.03, 0.08]
  period: 0.1
load:
  spring_F0: 7.0
  spring_k: 200.0
  spring_x0: 0.03
