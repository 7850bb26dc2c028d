# ETEL ILD(B) 06-030 linear ironless PMSM, identified values of Persson 2005 Table 6.1
# (p. 122). SI units. Pole period 32 mm (§6.2): theta_e = 2 pi x / 0.032.
# Travel (end stops) is not given in the thesis; its strokes span 30-140 mm.
motor:
  name: ETEL ILD 06-030
  R: 4.43          # ohm, phase resistance
  L: 1.0e-3        # H, phase inductance (Table 2.2 implies 1.008e-3; Table 6.1 prints 0.0010)
  K_m: 7.82        # V s/m, back-EMF constant (force constant 3/2 K_m = 11.73 N/A)
  K_f: 2.94        # N s/m, viscous friction
  m: 0.768         # kg, moving mass
  pole_period: 0.032   # m
  x_min: 0.0       # m
  x_max: 0.2       # m
