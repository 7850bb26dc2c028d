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

# Loopback-only discovery for every process a test starts (ROS_SETUP.md, mandatory here).
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'

# A noise-free, unquantised current sensor and an exact encoder: for closed-form checks.
EXACT = CurrentSensorConfig(noise_std=0.0, adc_bits=0, encoder_resolution=0.0)

# Domain ids 60..99 for tests, offset by the process id so parallel CI runs differ.
_DOMAINS = itertools.cycle(range(60 + os.getpid() % 10, 100, 1))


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
