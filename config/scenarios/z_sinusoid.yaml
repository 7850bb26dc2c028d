# Zhou 2018 §5.2 (c), Table 5.1 "Sinusoidal": theta_ref = A sin(10 t), reversing every
# 0.31 s, on the stepper of Zhou's rig (assumed data, config/motors/zhou_2018_hsm.yaml).
# Design (iii) + friction compensation fed by the low-cost MRPS through LRHC alone (row 7);
# the encoder is the truth. Thesis: 1.58 deg mech p-p (encoder, design iii: 1.67).
# `motor_drive_zhou table` runs every row and test of Table 5.1 from this file.
motor_file: zhou_2018_hsm.yaml
motor:
  K_C: 0.01                  # N m, the 4N detent: calibrated on row 1 (motor_drive_zhou calibrate)
run:
  name: Z-sinusoid
  description: Zhou Table 5.1, sinusoid, design (iii) + FC on MRPS + LRHC
  duration: 1.9              # three periods of 0.63 s
  seed: 91
  x0: 0.0
sensor:
  noise_std: 0.005                             # A (digest §8.3)
  encoder_resolution: 1.5707963e-4             # rad: 40 000 counts per revolution
model_error: {K_C: 0.0}                        # the drive does not model the detent
load:
  # the rig's dry friction (digest §8.4 [A]; coulomb calibrated on Table 5.1 row 1 by
  # `motor_drive_zhou calibrate`, static 4/3 of it)
  coulomb: 0.01              # N m
  static: 0.0133             # N m, breakaway
  stribeck_v: 0.1            # rad/s
  coulomb_v_eps: 0.01        # rad/s: creep below it (RK4 stable at T_s / 4)
plant:
  # the once-per-electrical-period detent (digest §8.4: what makes Zhou's 50 peaks/rev)
  ripple_amplitude: 0.005    # N m
  ripple_period: 0.12566371  # rad: 2 pi / 50
ekf:
  # Zhou's linear dq filter (§3.2, Table 3.1): Q and R as given where the thesis gives them
  # (Q_id = Q_iq = 1, R_id = R_iq = 0.1 of the three tried, R_theta = 1: position_sensor.std
  # 1 deg); Q of speed, angle and load are not given: the smallest speed error of
  # `motor_drive_zhou filter` (0.18 rad/s rms on the speed steps)
  model: dq_decoupled
  # the real-motor profile's sensorless drive (an R state, the power-on staircase) is not
  # Zhou's: his filter has no R state and the position sensor gives the angle
  estimate_resistance: false
  R1: [1.0, 1.0, 0.1, 1.0e-6, 1.0e-4]
  R2: [0.1, 0.1]
startup:
  # nor does the real-motor profile's power-on staircase apply: it needs current loops
  # on a held frame, Zhou's position loop has none (the sensor gives the angle)
  bridge_identification: 0.0
mrps:
  enabled: true
position_sensor:
  source: mrps_lrhc
  lrhc_file: zhou_2018_mrps.yaml
  std: 1.0                   # deg mech: R_MRPS = 1 (Zhou §3.3, read as deg^2)
controller:
  design: pid_position
  feedback: sensor
  i_max: 2.0
  pid:
    design: iii
    friction_compensation: true
    bandwidth: 94.25         # rad/s (15 Hz): calibrated on row 1 (motor_drive_zhou calibrate)
    fc_magnitude: 0.01       # N m: m of (2.8) = the rig's Coulomb friction, known
    k_w: 0.0236              # N m s/rad: J 5 w_b, the speed loop 5x the position loop (digest §2.5)
reference:
  kind: sinusoid
  amplitude: 1.0             # rad: not given (digest §6.3); peak 95 rpm, 100 rad/s^2
  omega: 10.0                # rad/s, Zhou §5.2
