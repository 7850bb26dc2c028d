# Persson §7.6.1, Figs 7.6-7.7 (H1): sensorless start-up of the hybrid stepper, the speed
# reference steps 0 -> 1000 rpm (104.72 rad/s) at t = 0. Thesis: current at its 4 A limit
# while accelerating, i_d ~ 0 after the first 20 ms, 1000 rpm within the 0.12 s window.
# The start angle comes from the current pulses of §5.3 (S-HSM2 table), as in the thesis.
motor_file: sonceboz_6600_20.yaml
run:
  name: H1
  description: HSM start-up 0 -> 1000 rpm, speed PI cascade of Table 7.2, sensorless
  duration: 0.12
  seed: 71
  x0: 0.0
inverter:
  T_s: 40.0e-6       # s, 25 kHz (§7.2)
  u_dc: 40.0         # V
sensor:
  encoder_resolution: 0.0     # rad: the reference encoder of configuration (a), exact here
ekf:
  # Persson §7.4.2, hand-tuned from reasoning: (i_a, i_b, Omega, theta_m, tau_L) and R2
  R1: [15.0, 15.0, 1.0e-4, 1.0e-5, 1.0e-6]
  R2: [0.05, 0.05]
monitor:
  v_max: 500.0               # rad/s (4800 rpm): beyond it the estimate is not physical
  observable_speed: 3.0      # rad/s (30 rpm, the thesis's low-speed limit, §7.7)
  # the H3 load step lifts the filtered innovation to 0.54 A while the estimate rides it
  # out (0.07 A in H1/H2); the linear motor's 0.5 A would declare a loss there
  innovation_max: 1.0
controller:
  design: pi_speed
  i_max: 4.0                 # A (§7.6.1)
reference:
  kind: step
  positions: [0.0, 104.72]   # rad/s: 0 -> 1000 rpm
  t_start: 0.0
startup:
  method: pulses
