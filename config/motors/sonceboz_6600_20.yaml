# Sonceboz 6600-20 two-phase hybrid stepper, Persson 2005 Table 7.1 (p. 164). SI units,
# position = rotor angle (rad). 50 pole pairs (200 steps/rev): theta_e = 50 theta_m.
# Bus 40 V, T_s = 40 us (§7.2). The cogging phase is not given (digest §10.19): 0 assumed.
motor:
  kind: hybrid_stepper
  name: Sonceboz 6600-20
  R: 0.50          # ohm, phase resistance (manufacturer, verified)
  L: 1.26e-3       # H, phase inductance (manufacturer, verified)
  K_m: 0.099       # V s/rad = N m/A, torque constant (no 3/2: two phases)
  K_f: 32.0e-5     # N m s/rad, viscous friction (GBOS; printed "Ns/rad")
  K_C: 0.035       # N m, cogging amplitude, sin(4 theta_e + phi) (GBOS)
  cogging_phase: 0.0   # rad, not given
  J: 3.0e-5        # kg m^2 (which test configuration is not stated)
  pole_pairs: 50

# The drive Persson runs this motor with, the default of every scenario on it (a scenario
# overrides single values).
inverter:
  T_s: 40.0e-6     # s, 25 kHz (§7.2)
  u_dc: 40.0       # V, two H-bridges
ekf:
  # Persson §7.4.2, hand-tuned from reasoning: (i_a, i_b, Omega, theta_m, tau_L) and R2
  R1: [15.0, 15.0, 1.0e-4, 1.0e-5, 1.0e-6]
  R2: [0.05, 0.05]
monitor:
  v_max: 500.0             # rad/s (4800 rpm): beyond it the estimate is not physical
  observable_speed: 3.0    # rad/s (30 rpm, the thesis's low-speed limit, §7.7)
  # the H3 load step lifts the filtered innovation to 0.54 A while the estimate rides it
  # out (0.07 A in H1/H2); the linear motor's 0.5 A would declare a loss there
  innovation_max: 1.0

# The winding under large current pulses (Persson §5.3; core/standstill/pulse_physics.py).
# Not in the thesis: an assumed saturation model fitted to Figs 5.4-5.5. spread_seed is the
# manufactured motor: the pulse table (config/pulses/) was calibrated on motor 1; the
# scenarios run on motor 11.
pulses:
  magnet_flux: 1.2e-3      # V s, the magnets' bias flux in a phase's teeth
  saturation_flux: 8.0e-3  # V s
  remanence: 0.45e-3       # V s, left by the last pulse
  spread: 0.1              # per electrical period and phase, 1 sigma of the bias flux
  angle_spread: 5.5        # deg el, 1 sigma of the bias angle per period and phase
  noise_std: 0.01          # A per peak reading
  spread_seed: 11
