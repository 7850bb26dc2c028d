"""
Node processes of the suite and the tests: loopback ROS environment, own session, tied to
the life of their parent, stopped in stages (ROS_SETUP.md, "Processes and signals").
"""

import argparse
import ctypes
import os
import signal
import subprocess
import sys
import time

from motor_drive.core.errors import ConfigError
from motor_drive.nodes.dds import dds_defaults, domain_id

__all__ = ['domain_id_arg', 'ros_environment', 'start_process', 'start_node', 'stop']

_PR_SET_PDEATHSIG = 1


def domain_id_arg(text: str) -> int:
    """argparse type of ``--domain-id`` (nodes.dds.domain_id)."""
    try:
        return domain_id(text)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def ros_environment(domain_id=None) -> dict:
    """Return the environment for a node process: the suite's DDS defaults, own domain id."""
    env = dds_defaults(dict(os.environ))
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(domain_id)
    elif 'ROS_DOMAIN_ID' not in env:
        env['ROS_DOMAIN_ID'] = str(1 + os.getpid() % 100)
    return env


def _die_with_parent() -> None:
    """In the child: SIGTERM when the parent dies, even by SIGKILL (Linux prctl)."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def start_process(argv, env: dict = None, **popen) -> subprocess.Popen:
    """
    Start ``argv`` in its own session (so a signal to the parent's group does not reach it
    twice) that ends when its parent ends, so a launcher or a test that is killed leaves
    no process running.
    """
    return subprocess.Popen(list(argv), env=env, start_new_session=True,
                            preexec_fn=_die_with_parent, **popen)


def start_node(module: str, ros_args, env: dict, **popen) -> subprocess.Popen:
    """Start node ``python -m module --ros-args ...`` as ``start_process`` does."""
    return start_process([sys.executable, '-m', module, '--ros-args', *ros_args], env, **popen)


def stop(procs, grace: float = 3.0) -> None:
    """SIGINT every process group, then SIGTERM, then SIGKILL after ``grace`` s each."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        alive = [p for p in procs if p.poll() is None]
        if not alive:
            return
        for p in alive:
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + grace
        while time.monotonic() < deadline and any(p.poll() is None for p in alive):
            time.sleep(0.02)
