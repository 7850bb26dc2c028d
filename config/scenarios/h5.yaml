# Persson §7.6.5, Fig. 7.12 (H5): the "sewing machine". Not position control: the speed
# reference reverses sign whenever the position estimate reaches one of two end positions
# 90 deg (mechanical) apart; more than 20 cycles per second. Thesis: precise end positions,
# no lost steps. The speed amplitude and switching logic are not given (digest §10.19):
# configuration (b) (the propeller, J/4) at +-800 rpm, which gives 20 cycles/s with the 4 A
# limit (configuration (a) reaches 15 cycles/s at 1000 rpm: its reversals take too long).
motor_file: sonceboz_6600_20.yaml
run:
  name: H5
  description: HSM sewing machine, reversals 90 deg mech apart, sensorless
  duration: 10.0
  seed: 75
  x0: 0.0
sensor: {encoder_resolution: 0.0}
plant: {m: 0.25}             # configuration (b): J/4 ...
model_error: {m: 0.25}       # ... and the drive knows it
controller: {design: pi_speed, i_max: 4.0}
reference:
  kind: sewing
  positions: [0.0, 1.5708]   # rad: the two end positions, 90 deg mech apart
  v_max: 83.78               # rad/s: 800 rpm
