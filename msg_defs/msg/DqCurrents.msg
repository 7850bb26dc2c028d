# Rotor-frame currents of sample k, through the estimated angle theta_e (Persson 3.7).
std_msgs/Header header
uint64 k
float64 theta_e             # electrical angle used for the Park transform [rad]
float64 i_d                 # [A]
float64 i_q                 # [A]
float64 i_d_ref             # [A]
float64 i_q_ref             # [A]
float64 u_d                 # commanded d voltage [V]
float64 u_q                 # commanded q voltage [V]
float64 position_ref        # position reference [m]
