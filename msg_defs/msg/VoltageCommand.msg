# Stator-frame voltage command for sample k. The inverter applies it over [k+1, k+2]
# (one sample of computation delay, as on the thesis's DSP).
std_msgs/Header header
uint64 k                    # sample index of the measurement this command answers
float64[2] u_ab             # commanded alpha/beta voltage [V]
bool enabled                # false: output disabled (inverter applies zero voltage)
string source               # who commands the inverter (arbitration is explicit)
string fault                # empty, or the reason the output is disabled
bool start_up               # a sample of the start-up sequence (homing, alignment): does
                            # not count toward the scenario's duration
