# Beyond the theses: the hybrid stepper below its sensorless speed range. From the pulses'
# start-up at 300 rpm (sensorless), 20 rpm for 0.4 s, then 300 rpm again. Persson §7.7 puts
# the sensorless limit at 30-40 rpm: at 20 rpm the back-EMF no longer carries the angle,
# and on the real-motor profile the EKF's angle passes 90 deg el within 0.6 s without the
# innovation showing it (--set controller.microstep.enabled=false). Below 40 rpm the drive
# microsteps instead (core.control.microstep): the current vector turned open loop at the
# reference speed, the estimator told that the rotor follows it; above 50 rpm the speed
# loop closes on the EKF again.
motor_file: sonceboz_6600_20.yaml
run:
  name: H-low-speed
  description: HSM 300 -> 20 -> 300 rpm, microstepped below 40 rpm
  duration: 0.75
  seed: 77
  x0: 0.0
sensor:
  encoder_resolution: 0.0
controller:
  design: pi_speed
  i_max: 4.0
  microstep:
    enabled: true
reference:
  kind: multi_step
  positions: [31.416, 2.0944, 31.416]    # rad/s: 300 rpm, 20 rpm from 0.1 s, 300 from 0.5 s
  t_start: 0.1
  period: 0.4
startup:
  method: pulses
