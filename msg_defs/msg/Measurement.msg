# What the inverter measures at sample k (the drive's only information in sensorless mode).
# Sample index k travels in every message of the lock-step loop (DESIGN.md §4).
std_msgs/Header header
uint64 k                    # sample index
float64 t                   # sample time [s] = k * T_s
float64[<=3] i_abc          # measured phase currents [A] (noise + ADC quantisation): a, b, c
                            # of a 3-phase motor, or the two windings a, b of a stepper
float64[2] i_ab             # Clarke of i_abc, amplitude-invariant (Persson 3.4), or i_abc [A]
float64[2] u_ab             # voltage commanded over [k, k+1] [V] (delayed, saturated); dead time
                            # and device drops are not in it: the DSP does not know them
float64 u_dc                # DC bus voltage [V]
bool encoder_valid          # true when an encoder position is present (evaluation/sensored runs)
float64 encoder_position    # encoder position [m] (linear) or [rad] (rotary)
float64 encoder_velocity    # speed from the reference sensor [m/s] or [rad/s]
float64 mrps_angle          # low-cost magnetic sensor (Zhou 2018), [0, 2 pi) [rad]; NaN: none
bool output_enabled         # false while the inverter output is disabled (safe state)
string command_authority    # who commands sample k (CommandAuthority.srv); only it answers
