# Stator-frame EKF state after the measurement update of sample k (Persson §4.6, (6.21)).
uint8 STATUS_UNINITIALISED=0
uint8 STATUS_TRACKING=1
uint8 STATUS_LOST=2
std_msgs/Header header
uint64 k
float64[5] x                # [i_alpha A, i_beta A, v_p m/s, x_p m, F_L N]
float64[25] covariance      # P, row-major 5x5
float64 theta_e             # estimated electrical angle, wrapped to [-pi, pi) [rad]
float64 position            # [m]
float64 velocity            # [m/s]
float64 load                # estimated load force [N]
float64 resistance          # estimated phase resistance [ohm]; NaN without that state
float64[2] innovation       # y_k - C x_prior [A]
float64 nis                 # normalised innovation squared of this update
bool observable             # false near zero speed (no EMF: Persson §4.10)
uint8 status
string fault                # empty, or why the lock was declared lost
