# Result of a standstill position detection (Persson ch. 5).
uint8 STATUS_RUNNING=1
uint8 STATUS_SUCCEEDED=2
uint8 STATUS_FAILED=3
std_msgs/Header header
uint8 status
string method               # "mam" (Persson §5.4)
float64 theta_e             # detected electrical angle in [0, 2 pi) [rad]
float64 position            # absolute position guess [m]
float64 position_in_period  # position modulo the electrical period [m]
float64 position_std        # 1-sigma uncertainty [m]
bool polarity_resolved      # the 180 deg el ambiguity was resolved
float64 polarity_margin     # distance ratio of the rejected to the chosen 180 deg candidate
uint32 measurements         # number of front-end measurements used
float64 duration            # [s]
string reason               # why it failed (empty on success)
