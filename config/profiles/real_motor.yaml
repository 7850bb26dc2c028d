# The "real motor" plant profile: one ETEL ILD 06-030 as it differs from the nominal data
# (Persson Table 6.1) that the drive's EKF and controller use. None of these values is in
# Persson 2005: each is a stated assumption of a production spread and a power stage.
# Select with --profile real_motor (motor_drive_scenario, motor_drive_sweep); the scenario
# file and --set still override single values.
plant:
  R: 1.08            # winding resistance 8 % above Table 6.1 at 20 degC
  L: 0.95
  K_m: 0.97          # magnets 3 % weaker
  K_f: 1.3           # guide friction 30 % higher
  m: 1.04            # cable chain and fixture
  thermal:
    enabled: true
    T_initial: 40.0  # degC: a warmed-up axis, R x 1.079 over 20 degC
    T_ambient: 25.0
  dead_time: 1.0e-6  # s: 1 us of an 80 us period at 80 V is 1.0 V per leg
  device_drop: 0.8   # V: MOSFET and shunt
  current_offset: [0.02, -0.015, 0.01]   # A
  current_gain: [1.01, 0.99, 1.005]
  ripple_amplitude: 0.5                  # N, 1.5 % of the continuous 32 N

# What the drive knows of this power stage, and the estimator for a motor that is not its
# model (beyond the thesis, README "Robustness"): the EKF estimates R as a sixth state and
# subtracts the expected bridge loss from the commanded voltage. The drive sets its own dead
# time (1 us = 1.0 V) and assumes 0.6 V of device drop: 0.2 V short of this plant's.
ekf:
  estimate_resistance: true
  inverter_drop: 1.6       # V per leg
