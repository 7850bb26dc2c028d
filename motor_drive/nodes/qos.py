"""Named QoS profiles of the suite (ROS_SETUP.md: reliable, keep-all for lock-step)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['LOCKSTEP', 'STATUS', 'RESEND_PERIOD', 'RESULT_QOS', 'AUTHORITY_QOS']

# Lock-step loop topics: reliable and keep-all, so no sample is ever dropped, not even for
# a slow recorder (a slow reader slows the loop down instead). Volatile: a subscriber that
# matched late is served by the inverter re-sending the sample it waits on (RESEND_PERIOD).
LOCKSTEP = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)

# Diagnostics, joint states, clock: reliable, volatile, deep enough (1000 messages = 10,000
# samples of /clock) that a busy recorder is not overrun.
STATUS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)

# Wall time (s) after which the inverter re-publishes the measurement it waits an answer
# for; the estimator and controller answer a repeated k with their cached messages.
RESEND_PERIOD = 0.25

# standstill_result is latched: a late subscriber (estimator, inverter) gets the last one.
RESULT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)

# command_authority: latched too, and deep enough that a claim and its release, a few ms
# apart, both reach every reader (the last one is the current owner).
AUTHORITY_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
