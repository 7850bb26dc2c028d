# Re-detection after a lost lock (issue 3 §3): the L-E2 start-up (MAM, homing), two moves,
# then, while the glider holds at 30 mm, an upset throws the angle estimate 180 deg el off
# (a shock or a glitch of the current sensor). The lock monitor declares the lock lost and
# the output goes off; with startup.redetect the glider comes to rest, MAM detects again,
# the EKF restarts there, homing finds the pole pair, and the moves go on.
motor_file: etel_ild06_030.yaml
run:
  name: L-redetect
  description: start-up, moves, an upset of the angle estimate at standstill, re-detection
  duration: 0.8
  seed: 43
  x0: 0.1377
  upset_at: 1.07
  upset_angle: 180.0
reference:
  kind: multi_step
  positions: [0.03, 0.08]
  period: 0.2
startup:
  method: mam
  homing: true
  redetect: true
