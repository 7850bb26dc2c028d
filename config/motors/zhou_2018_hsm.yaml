# The hybrid stepper of Zhou 2018 (KTH/ABB rig). The thesis gives only the 50 pole pairs and
# T_s = 50 us (Table 3.1); every other value is an ASSUMPTION, the digest's §1.8 simulation
# defaults, not the rig's data. SI units, position = rotor angle (rad), theta_e = 50 theta_m.
motor:
  kind: hybrid_stepper
  name: Zhou 2018 HSM (assumed data)
  R: 1.0           # ohm            digest §1.8 [A]
  L: 2.0e-3        # H              digest §1.8 [A]
  K_m: 0.35        # N m/A = V s/rad digest §1.8 [A]
  K_f: 1.0e-4      # N m s/rad, viscous (K_v in Zhou) digest §1.8 [A]
  # detent 4N (= sin(4 theta_e)), "usually 10 % of the holding torque" (Zhou §2.2): the
  # drive's model leaves it out (Zhou §5.6.2; model_error.K_C = 0 in the z_ scenarios)
  K_C: 0.02        # N m            digest §8.4 [A], calibrated on Table 5.1 row 1
  cogging_phase: 0.0
  J: 5.0e-5        # kg m^2, motor + couplings + brake digest §1.8 [A]
  pole_pairs: 50   # Zhou §5.6.2

# The drive of Zhou's rig, the default of every scenario on this motor.
inverter:
  T_s: 50.0e-6     # s, 20 kHz (Zhou Table 3.1)
  u_dc: 24.0       # V, assumed (digest §1.8)
monitor:
  v_max: 500.0             # rad/s: beyond it the estimate is not physical
  observable_speed: 3.0    # rad/s
  innovation_max: 1.0      # A (as the Sonceboz stepper: config/motors/sonceboz_6600_20.yaml)
