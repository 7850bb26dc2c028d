# Zhou 2018 §4.1.2: the data an LRHC fit needs. The stepper turns slowly (10 rpm, a little
# over one revolution) under speed control on the high-end encoder (40 000 counts/rev, the
# truth), while the low-cost magnetic sensor (MRPS, digest §8.3 model) is read every sample.
# `motor_drive_lrhc calibrate --scenario z_lrhc_slow` fits and validates on it.
motor_file: sonceboz_6600_20.yaml
run:
  name: Z-LRHC-slow
  description: HSM at 10 rpm on the encoder, MRPS recorded (LRHC calibration run)
  duration: 6.5
  seed: 81
  x0: 0.0
inverter: {T_s: 40.0e-6, u_dc: 40.0}
sensor:
  encoder_resolution: 1.5707963e-4   # rad: 40 000 counts per revolution (digest §8.3)
ekf:
  R1: [15.0, 15.0, 1.0e-4, 1.0e-5, 1.0e-6]     # Persson §7.4.2
  R2: [0.05, 0.05]
monitor: {v_max: 500.0, observable_speed: 3.0, innovation_max: 1.0}
controller:
  design: pi_speed
  feedback: encoder          # the calibration rides on the reference sensor
  i_max: 4.0
reference:
  kind: step
  positions: [1.0472, 1.0472]   # rad/s: 10 rpm from the start
mrps:
  enabled: true
