# Re-detection on the hybrid stepper (issue 9, beyond the thesis): H1 from the pulses, then
# at 0.15 s, at 1000 rpm, an upset throws the angle estimate 180 deg el off. The lock monitor
# declares the loss and the output goes off (shorted windings brake the rotor); with
# startup.redetect the pulses run again once it is at rest, the EKF restarts there, and the
# speed step comes again.
motor_file: sonceboz_6600_20.yaml
run:
  name: H-redetect
  description: HSM at 1000 rpm, an upset of the angle estimate, pulses again at rest
  duration: 0.6
  seed: 76
  x0: 0.0
  upset_at: 0.15
  upset_angle: 180.0
sensor: {encoder_resolution: 0.0}
controller: {design: pi_speed, i_max: 4.0}
reference:
  kind: step
  positions: [0.0, 104.72]   # rad/s: 0 -> 1000 rpm
startup:
  method: pulses
  redetect: true
