# Simulated plant state at sample k. Evaluation only: no drive algorithm subscribes to it.
std_msgs/Header header
uint64 k
float64[2] i_ab             # [A]
float64 velocity            # [m/s] or [rad/s]
float64 position            # [m] or [rad]
float64 theta_e             # wrapped to [-pi, pi) [rad]
float64 load_force          # external load + force ripple [N], or torque [N m] (rotary)
float64 winding_temperature # [degC]; NaN without the thermal model
