# Sensorless start-up from an unknown position (issue 3, Persson ch. 5 + §6.7.2): MAM
# standstill detection on the glider at rest, EKF initialised from its result, homing, then L-E2.
# run.x0 is the true start; the drive does not know it.
motor_file: etel_ild06_030.yaml
run:
  name: L-E2-startup
  description: MAM detection at an unknown position, homing, then steps 30 <-> 80 mm
  duration: 0.6
  seed: 41
  x0: 0.1377
reference:
  kind: multi_step
  positions: [0.03, 0.08]
  period: 0.1
startup:
  method: mam
  # beyond the thesis: find the pole pair at the lower end stop (core/homing.py); MAM alone
  # gets it right in ~70 % of the starts (S-MAM1), and a wrong pole pair shifts every target
  homing: true
