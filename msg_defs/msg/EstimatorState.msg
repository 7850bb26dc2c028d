# Stator-frame EKF state after the measurement update of sample k (Persson §4.6, (6.21),
# (7.7)). Units of the motor: m, m/s and N for the linear motor; rad, rad/s and N m for the
# rotary hybrid stepper (whose currents are the windings a, b).
uint8 STATUS_UNINITIALISED=0
uint8 STATUS_TRACKING=1
uint8 STATUS_LOST=2
std_msgs/Header header
uint64 k
float64[5] x                # [i_alpha A, i_beta A, speed, position, load]
float64[25] covariance      # P, row-major 5x5
float64 theta_e             # estimated electrical angle, wrapped to [-pi, pi) [rad]
float64 position            # [m] or [rad]
float64 velocity            # [m/s] or [rad/s]
float64 load                # estimated load [N] or [N m]
float64 resistance          # estimated phase resistance [ohm]; NaN without that state
float64 inductance          # the EKF's phase inductance [H]: the datasheet's, or measured
                            # at power-on (the controller's current loops follow it)
float64 sensor_position     # the position sensor's processed reading (encoder, MRPS +
                            # LRHC, unwrapped; Zhou 2018) [m] or [rad]; NaN: sensorless
float64[2] innovation       # y_k - C x_prior [A]
float64 nis                 # normalised innovation squared of this update
bool observable             # false near zero speed (no EMF: Persson §4.10)
uint8 status
string fault                # empty, or why the lock was declared lost
