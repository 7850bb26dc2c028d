"""
The DDS environment of every process of the suite (ROS_SETUP.md): discovery on loopback,
its own domain id (set by the launcher), and user data over UDP loopback.

Why not Fast DDS's shared memory (issue 7): its writers declare a reader's port dead when
the reader has not taken from it for 1 s (SharedMemGlobal::Port::WatchTask; the timeout
rmw_fastrtps fixes for ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) and regenerate the port.
An estimator SIGSTOPped for 10 s then received no measurement for the 110 s the run had
left, while its own messages still went out and discovery kept it matched (most likely a
race in that regeneration: read in the Fast DDS 3.2.3 source, not reproduced in
isolation). The profile ``config/fastdds/user_data_over_udp.xml`` announces a UDP loopback
locator only; the graph runs as fast as over shared memory (README).
"""

import os

from motor_drive.core.config import config_dir
from motor_drive.core.errors import ConfigError

__all__ = ['dds_defaults', 'check_environment', 'domain_id', 'PROFILE']

PROFILE = config_dir() / 'fastdds' / 'user_data_over_udp.xml'


def dds_defaults(env):
    """
    Fill in the suite's defaults in the mapping ``env`` (an explicit value is kept: multi-host
    use overrides the discovery range, and then no profile is imposed); return it.
    """
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST':
        env.setdefault('FASTDDS_DEFAULT_PROFILES_FILE', str(PROFILE))
    return env


def domain_id(text: str) -> int:
    """
    Return ROS_DOMAIN_ID ``text`` as a number. Fast DDS's ports are 7400 + 250 id + ...:
    beyond 232 they pass 65535, and it only logs that; so it is refused here.
    """
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 232:
        raise ConfigError(f'ROS_DOMAIN_ID must be within 0..232, got {text!r}')
    return value


def check_environment() -> None:
    """Apply the defaults to this process, before its first rclpy context; check its domain."""
    dds_defaults(os.environ)
    if os.environ.get('ROS_DOMAIN_ID'):         # empty: rcl's default domain, 0
        domain_id(os.environ['ROS_DOMAIN_ID'])
