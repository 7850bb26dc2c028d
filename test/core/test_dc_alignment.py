"""DC alignment baseline (Persson §4.9/§6.4.3): aligned angle, travel, dead-point start."""

import math

import numpy as np
import pytest

from motor_drive.core.inverter import CurrentSensorConfig, InverterConfig
from motor_drive.core.motors.linear_pmsm import LinearPmsm
from motor_drive.core.loads import LoadConfig
from motor_drive.core.plant import SimulatedPlant
from motor_drive.core.standstill.dc_alignment import align, DcAlignmentConfig


@pytest.mark.parametrize('theta_start_deg', [37.0, 180.0 + 90.0, 90.0 + 180.0 - 0.01])
def test_glider_settles_on_the_final_angle(etel, rng, theta_start_deg):
    """From any start, incl. 180 deg el from the first vector (its dead point)."""
    x0 = 0.064 + math.radians(theta_start_deg) / etel.p
    plant = SimulatedPlant(LinearPmsm(etel), InverterConfig(), CurrentSensorConfig(),
                           LoadConfig(coulomb=0.5), x0, rng)
    cfg = DcAlignmentConfig()
    r = align(plant, cfg, etel)
    err = (etel.p * plant.x[3] - r.theta_e + math.pi) % (2 * math.pi) - math.pi
    assert abs(math.degrees(err)) < 1.0
    assert abs(plant.x[2]) < 1e-3                          # at rest
    assert r.travel < 0.9 * etel.pole_period               # at most ~3/4 period + overshoot
    np.testing.assert_allclose(r.peak_current, cfg.current, rtol=0.1)
