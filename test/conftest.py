"""Shared fixtures: thesis motor data, seeded RNG, isolated ROS domains for graph tests."""

import itertools
import os
import pathlib

import numpy as np
import pytest

from motor_drive.core.config import load_yaml
from motor_drive.core.inverter import CurrentSensorConfig
from motor_drive.core.motors import motor_params
from motor_drive.core.motors.hybrid_stepper import HybridStepperParams
from motor_drive.core.motors.linear_pmsm import LinearPmsmParams
from motor_drive.nodes.dds import dds_defaults

# Loopback-only discovery for every process a test starts (ROS_SETUP.md, mandatory here),
# and the suite's other DDS defaults (motor_drive.nodes.dds).
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
dds_defaults(os.environ)

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'

# A noise-free, unquantised current sensor and an exact encoder: for closed-form checks.
EXACT = CurrentSensorConfig(noise_std=0.0, adc_bits=0, encoder_resolution=0.0)


def _domains():
    """
    This process's cycle of test domain ids: 60..99 (or MOTOR_DRIVE_TEST_DOMAINS, e.g.
    100-139, for a second test run beside one) split between the pytest-xdist workers
    (gw0, gw1, ...) so two graph tests running at once never share a domain, and offset by
    the process id so parallel runs differ.
    """
    first, last = map(int, os.environ.get('MOTOR_DRIVE_TEST_DOMAINS', '60-99').split('-'))
    workers = int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1'))
    worker = int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0')[2:])
    size = (last + 1 - first) // workers
    ids = range(first + worker * size, first + (worker + 1) * size)
    start = os.getpid() % size
    return itertools.cycle(list(ids[start:]) + list(ids[:start]))


_DOMAINS = _domains()


@pytest.fixture
def etel() -> LinearPmsmParams:
    """The ETEL ILD 06-030 of Persson Table 6.1, loaded from config/motors/."""
    return motor_params(load_yaml(CONFIG / 'motors' / 'etel_ild06_030.yaml')['motor'])


@pytest.fixture
def hsm() -> HybridStepperParams:
    """The Sonceboz 6600-20 of Persson Table 7.1, loaded from config/motors/."""
    return motor_params(load_yaml(CONFIG / 'motors' / 'sonceboz_6600_20.yaml')['motor'])


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20050101)


@pytest.fixture
def domain_id() -> int:
    """A ROS_DOMAIN_ID of this test's own."""
    return next(_DOMAINS)


def pytest_collection_modifyitems(items) -> None:
    """
    Run the tests marked ``long`` first, the longest (``long(rank=0)``) first of all: with
    scripts/test.sh's two workers taking two tests at a time, they start on both workers
    at once and the run ends on both together, not on one of them.
    """
    def order(item):
        mark = item.get_closest_marker('long')
        return (0, mark.kwargs.get('rank', 1)) if mark else (1, 0)
    items.sort(key=order)
