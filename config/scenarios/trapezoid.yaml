# A general waypoint move (not a thesis experiment): sensorless trapezoidal profile through
# 30 -> 120 -> 60 mm at 0.8 m/s and 20 m/s^2, dwelling 50 ms at each waypoint.
motor_file: etel_ild06_030.yaml
run:
  name: trapezoid
  description: sensorless trapezoid moves 30 -> 120 -> 60 mm
  duration: 0.5
  seed: 31
  x0: 0.03
reference:
  kind: trapezoid
  positions: [0.03, 0.12, 0.06]
  t_start: 0.02
  period: 0.05
  v_max: 0.8
  a_max: 20.0
