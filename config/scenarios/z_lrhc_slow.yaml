# Zhou 2018 §4.1.2: the data an LRHC fit needs. The stepper of Zhou's rig turns slowly
# (10 rpm, a little over one revolution) under position control (design iii) on the
# high-end encoder (40 000 counts/rev, the truth), while the low-cost magnetic sensor (MRPS,
# digest §8.3 model) is read every sample.
# `motor_drive_lrhc calibrate --scenario z_lrhc_slow` fits and validates on it; the fit the
# z_ scenarios use is config/lrhc/zhou_2018_mrps.yaml, made so.
motor_file: zhou_2018_hsm.yaml
run:
  name: Z-LRHC-slow
  description: HSM at 10 rpm on the encoder, MRPS recorded (LRHC calibration run)
  duration: 6.5
  seed: 81
  x0: 0.0
sensor:
  noise_std: 0.005                             # A (digest §8.3)
  encoder_resolution: 1.5707963e-4             # rad: 40 000 counts per revolution
model_error: {K_C: 0.0}                        # the drive does not model the detent
ekf:
  R1: [15.0, 15.0, 1.0e-4, 1.0e-5, 1.0e-6]     # Persson §7.4.2
  R2: [0.05, 0.05]
startup:
  # the real-motor profile's power-on staircase is the sensorless drive's: it needs current
  # loops on a held frame, and Zhou's position loop has none (the sensor gives the angle)
  bridge_identification: 0.0
position_sensor: {source: encoder, std: 0.003}
controller:
  design: pid_position
  feedback: sensor
  i_max: 2.0
  pid: {design: iii}
reference:
  kind: speed_steps
  positions: [1.0472, 1.0472]   # rad/s: 10 rpm from the start
  period: 100.0
mrps:
  enabled: true
