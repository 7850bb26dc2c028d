# ETEL ILD(B) 06-030 linear ironless PMSM, identified values of Persson 2005 Table 6.1
# (p. 122). SI units. Pole period 32 mm (§6.2): theta_e = 2 pi x / 0.032.
# Travel (end stops) is not given in the thesis; its strokes span 30-140 mm.
motor:
  kind: linear_pmsm
  name: ETEL ILD 06-030
  R: 4.43          # ohm, phase resistance
  L: 1.0e-3        # H, phase inductance (Table 2.2 implies 1.008e-3; Table 6.1 prints 0.0010)
  K_m: 7.82        # V s/m, back-EMF constant (force constant 3/2 K_m = 11.73 N/A)
  K_f: 2.94        # N s/m, viscous friction
  m: 0.768         # kg, moving mass
  pole_period: 0.032   # m
  x_min: 0.0       # m
  x_max: 0.2       # m
monitor:
  # from 0.2 m/s the EMF (1.6 V) is above what the bridge's dead time and drop leave of
  # the voltage (1.8 V per leg uncompensated): there the innovation is weighed against the
  # speed (core/lock_monitor.py)
  angle_bound_speed: 0.2   # m/s

# Magnetic Anisotropy Method front end of this motor (Persson §5.4, signal model (5.18)).
# Not measured in the thesis: amplitudes chosen so that the simulated stroke scan has the
# character of Figs 5.14-5.15 (irregular, non-symmetric curves); see core/standstill.
mam:
  L_e: 2.0e-6            # H, anisotropy inductance amplitude
  imbalance: [1.2e-6, -0.8e-6, 0.5e-6]   # H, L_aa - L_bb of the three excited pairs
  irregularity: 0.15     # magnet-to-magnet spread of the anisotropy
  first_harmonic: 0.08   # one-period term relative to L_e
  polarity: 0.25         # DC-bias polarity term relative to L_e (assumption, see code)
  offset: 0.02           # V, neutral-point amplifier offset
  noise_std: 2.0e-4      # V
  f_resonance: 350.0e+3  # Hz, Persson Fig. 5.13
  damping: 0.35
  f_highpass: 40.0e+3    # Hz
  magnet_seed: 7
