# The state of a CiA 402 drive as the host bridge (can_bridge) sees it. Latched
# (transient local, depth 1): a late subscriber gets the present state.
std_msgs/Header header
string joint              # the joint's name (joint_states / joint_commands)
string state              # CiA 402 state: "OPERATION ENABLED", "FAULT", ...; "UNKNOWN"
uint16 statusword         # 0x6041, as last received
uint16 error_code         # 0x603F: the code of the drive's fault (0: none)
string mode               # the joint_commands field followed: "position" or "velocity"
bool following            # joint_commands are followed (enabled, not stopped or halted)
string reason             # why: the fault, the stop, the last request
float64 command_age_max   # s: the oldest a joint command got before the next one replaced
                          # it, since enabled (the transport's lateness plus the command
                          # period; commands stamped with when they were computed)
