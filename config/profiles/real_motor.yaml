# The "real motor" plant profile: how one motor instance differs from the nominal data that
# the drive's EKF and controller use, one mapping per motor kind. None of these values is in
# Persson 2005: each is a stated assumption of a production spread and a power stage.
# Select with --profile real_motor (motor_drive_scenario, motor_drive_sweep); the scenario
# file and --set still override single values.

# One ETEL ILD 06-030 against Table 6.1.
linear_pmsm:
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
  # time (1 us = 1.0 V) and assumes 0.6 V of device drop: 0.2 V short of this plant's, and
  # a fade of 0.1 A against this bridge's 0.05 A.
  ekf:
    estimate_resistance: true
    inverter_drop: 1.6       # V per leg
    inverter_fade: 0.1       # A
    # R walks as a winding heats: the bridge's loss, which a fast R would take up and then
    # trade against the EMF, is fitted at power-on instead (startup.bridge_identification)
    resistance_walk: 1.0     # ohm/sqrt(s)
    resistance_walk_homing: 1.0
    # the start-up's friction run reverses against the dry friction, a load step of twice
    # its value, which Persson's slow walk followed too late: the angle was lost (README)
    load_walk_friction_run: 100
  startup:
    # the drive measures its current sensors' offsets with the output off first: without
    # it the offsets above creep the angle at the homing stall when R is high (README)
    current_calibration: 0.02
    # then, at rest, a staircase of d-axis currents: R, the bridge's drop and its fade
    # fitted to the steps (estimation.bridge_fit)
    bridge_identification: 0.1
    bridge_identification_levels: [0.1, 0.25, 0.5, 1.0, 2.0]

# One Sonceboz 6600-20 against Table 7.1 (issue 9: the plant richer than the EKF's model).
hybrid_stepper:
  plant:
    R: 1.05            # winding 5 % above Table 7.1 at 20 degC
    L: 0.97
    K_m: 0.97          # magnets 3 % weaker
    K_f: 1.3
    thermal:
      enabled: true
      T_initial: 40.0  # degC: warmed up, R x 1.079 over 20 degC
      T_ambient: 25.0
      heat_capacity: 40.0        # J/K (assumed: a 300 g NEMA 23 class stepper)
      thermal_resistance: 8.0    # K/W (10.5 W nominal, about 85 K rise)
    dead_time: 0.2e-6  # s: 0.2 us of a 40 us period at 40 V is 0.2 V per leg
    device_drop: 0.05  # V per leg: MOSFETs of 15 mOhm at 3 A
    current_offset: [0.01, -0.01]
    current_gain: [1.01, 0.99]
    # the second detent harmonic the EKF's model (7.3) leaves out: sin(8 theta_e + phi),
    # 20 % of K_C, as a torque counted like a load
    ripple_amplitude: 0.007      # N m
    ripple_period: 0.0157080     # rad: one eighth of the electrical period 2 pi / 50
    ripple_phase: 0.5            # rad
  load:
    coulomb: 0.004     # N m: dry friction of the bearings, about 0.4 % of the holding torque
    coulomb_v_eps: 0.01
  # The drive as on the linear motor: R as a sixth EKF state walking as slowly as a winding
  # heats, the current sensors' offsets measured with the output off, then the d-axis
  # staircase that fits R and the bridge's loss (the drive is told no bridge at all here:
  # without the fit, the dead time's 0.2 V per leg outweighs the EMF below 100 rpm)
  ekf:
    estimate_resistance: true
    # 2 % of R per sqrt(s) (the thermal time constant is 320 s); at 1 ohm/sqrt(s), as on
    # the linear motor's 4.4 ohm, R i_q and the EMF share the q axis at 1000 rpm and R
    # went from 0.57 to -0.07 ohm within H1's 0.12 s
    resistance_walk: 0.01    # ohm/sqrt(s)
  startup:
    current_calibration: 0.02
    bridge_identification: 0.1
