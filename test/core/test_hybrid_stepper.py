"""The hybrid stepper, Persson (7.1)-(7.5) and Table 7.1, on the shared core (issue 9)."""

import dataclasses
import math

import numpy as np
import pytest

from motor_drive.core.ekf import EkfConfig, jacobian, make_ekf, predict_state
from motor_drive.core.errors import ConfigError
from motor_drive.core.motors import motor_params
from motor_drive.core.motors.hybrid_stepper import HybridStepperParams
from motor_drive.core.motors.stator_frame import derivatives
from motor_drive.core.scenario import load_scenario, run_in_process
from motor_drive.tools.scenarios import resolve_scenario


# Persson §7.4.2: hand-tuned R1 over (i_a, i_b, Omega, theta_m, tau_L) and R2
HSM_EKF = EkfConfig(R1=(15.0, 15.0, 1e-4, 1e-5, 1e-6), R2=(0.05, 0.05))
T_S = 40e-6


def test_the_motor_file_is_table_7_1(hsm):
    assert (hsm.R, hsm.L, hsm.K_m, hsm.K_f, hsm.K_C, hsm.J) == (0.5, 1.26e-3, 0.099, 32e-5,
                                                                 0.035, 3.0e-5)
    assert hsm.pole_pairs == 50 and hsm.phases == 2 and hsm.position_unit == 'rad'
    # 200 full steps per revolution: one electrical period is 4 steps of 1.8 deg
    assert math.degrees(hsm.pole_period) == pytest.approx(4 * 1.8)


def test_a_linear_only_key_in_an_hsm_file_is_refused(hsm):
    with pytest.raises(ConfigError, match=r'motor\.m: unknown key'):
        motor_params({'kind': 'hybrid_stepper', 'm': 0.768})
    with pytest.raises(ConfigError, match=r"motor\.kind = 'stepper'"):
        motor_params({'kind': 'stepper'})


def test_cogging_has_four_detents_per_electrical_period(hsm):
    """No current: the torque is -K_C sin(4 theta_e + phi), zero at 4 stable detents."""
    thetas = np.linspace(0.0, hsm.pole_period, 2001)[:-1]
    tau = np.array([derivatives((0.0, 0.0, 0.0, t), (0.0, 0.0), 0.0, hsm)[2] * hsm.J
                    for t in thetas])
    np.testing.assert_allclose(tau.max(), hsm.K_C, rtol=1e-5)
    stable = np.flatnonzero((tau[:-1] > 0) & (tau[1:] <= 0))    # restoring zero crossings
    assert len(stable) + (tau[-1] > 0 and tau[0] <= 0) == 4


def test_jacobian_is_the_derivative_of_the_prediction(hsm):
    """(7.9) as corrected (digest §10.3) against central differences of (7.1)-(7.5)."""
    x = [1.3, -0.7, 80.0, 0.0123, 0.05]
    u = (3.0, -2.0)
    G = np.array(jacobian(x, hsm))
    def g(y):          # (x+ - x)/T_s - B u = g(x), from the Euler prediction
        return (np.array(predict_state(y, u, hsm, T_S)) - np.array(y)) / T_S

    num = np.zeros((5, 5))
    for j in range(5):
        dx = 1e-7 * max(1.0, abs(x[j]))
        hi, lo = list(x), list(x)
        hi[j] += dx
        lo[j] -= dx
        num[:, j] = (g(hi) - g(lo)) / (2 * dx)
    np.testing.assert_allclose(G[:4], num[:4], rtol=1e-6, atol=1e-6)
    # the cogging term the printed (7.9) gets wrong: -(200 K_C / J) cos(200 theta_m + phi)
    no_cog = np.array(jacobian(x, hsm.scaled(K_C=0.0)))
    assert G[2, 3] - no_cog[2, 3] == pytest.approx(
        -200 * hsm.K_C / hsm.J * math.cos(200 * x[3]), rel=1e-9)


def _open_loop_run(mp, rpm, seconds, theta0, seed=3):
    """The stepper run open loop (a rotating 6 V vector) and the EKF started at theta0."""
    from motor_drive.core.motors import plant_motor
    from motor_drive.core.plant import rk4_step
    rng = np.random.default_rng(seed)
    model = plant_motor(mp)
    ekf = make_ekf(mp, HSM_EKF, T_S, theta0)
    x = [0.0, 0.0, 0.0, 0.0]
    w_e = rpm / 60.0 * 2 * math.pi * mp.pole_pairs
    errs, speeds = [], []
    for k in range(int(seconds / T_S)):
        # ramp the frequency over the first 0.1 s so the rotor pulls in
        t = k * T_S
        phase = w_e * (t * t / 0.2 if t < 0.1 else t - 0.05)
        u = (6.0 * math.cos(phase), 6.0 * math.sin(phase))
        i_meas = (x[0] + 0.01 * rng.standard_normal(), x[1] + 0.01 * rng.standard_normal())
        ekf.update(i_meas)
        xh = ekf.x_list()
        errs.append(math.remainder(mp.p * (xh[3] - x[3]), 2 * math.pi))
        speeds.append((xh[2], x[2]))
        ekf.predict(u)
        for _ in range(4):
            x = rk4_step(model, x, u, lambda _p, _v: 0.0, T_S / 4)
    return np.array(errs), np.array(speeds)


def test_ekf_follows_an_open_loop_stepper(hsm):
    """
    Persson's HSM EKF (§7.4, hand-tuned R1/R2) on a stepper run open loop at 150 rpm: the
    speed is the synchronous one, 2 pi f_e / 50 (closed form), and the estimate follows
    within a few electrical degrees, started 30 deg el off (§6.2 H1 tolerates 45).
    """
    errs, speeds = _open_loop_run(hsm, 150.0, 0.3, math.radians(30.0) / hsm.p)
    last = slice(-2500, None)                             # the last 0.1 s
    np.testing.assert_allclose(speeds[last, 1].mean(), 150.0 / 60 * 2 * math.pi, rtol=1e-4)
    np.testing.assert_allclose(speeds[last, 0].mean(), speeds[last, 1].mean(), rtol=0.01)
    assert np.degrees(np.abs(errs[last])).max() < 5.0


# --- Persson §7.6 experiments, in-process (the README's HSM table) ---------------------

def _run(name, **sections):
    from motor_drive.core.metrics import summarise_speed
    from motor_drive.core.scenario import load_scenario, run_in_process
    from motor_drive.tools.scenarios import resolve_scenario
    cfg = load_scenario(resolve_scenario(name), sections)
    trace = run_in_process(cfg)
    return trace, summarise_speed(trace, cfg.motor.phases, cfg.load.step_time)


@pytest.mark.parametrize('inertia', [1.0, 0.25])
def test_h1_start_up_to_1000_rpm(inertia):
    """
    §7.6.1 (Figs 7.6-7.7), configurations (a) J and (b) J/4: 1000 rpm within the 0.12 s
    window, the current at its 4 A limit while accelerating, i_d ~ 0 after 20 ms.
    """
    trace, s = _run('h1', plant={'m': inertia}, model_error={'m': inertia})
    assert not s['lock_lost']
    assert s['reach_time_s'] < 0.12
    assert trace['i_dq'][:, 1].max() >= 4.0
    assert s['i_d_max_after_20ms_a'] < 0.1 * 4.0


def _time_to(trace, rpm):
    w = trace['v_true'] * 60 / (2 * math.pi)
    return trace['t'][np.flatnonzero(w >= rpm)[0]]


def test_h1_acceleration_is_torque_limited():
    """
    Up to 500 rpm the 4 A limit sets the pace: no faster than J w / (4 A K_m) (closed
    form: 4.0 ms for J, 1.0 ms for J/4), so the light rotor of (b) is about 4x quicker.
    """
    hsm = HybridStepperParams()
    w = 500 * 2 * math.pi / 60
    times = []
    for f in (1.0, 0.25):
        trace, _s = _run('h1', plant={'m': f}, model_error={'m': f})
        closed = f * hsm.J * w / (4.0 * hsm.K_m)
        t = _time_to(trace, 500.0)
        assert closed <= t <= 1.5 * closed + 0.5e-3
        times.append(t)
    assert 3.0 < times[0] / times[1] <= 4.0


def test_h2_speed_step_within_30_ms():
    """
    §7.6.2 (Fig. 7.8): 500 -> 550 rpm, the new speed within 30 ms, no lost lock, and the
    final precision of +-0.1 rpm (the mean over the last 20 ms, 0.2 s after the step).
    """
    _t, s = _run('h2')
    assert not s['lock_lost'] and s['reach_time_s'] < 0.030
    assert abs(s['final_speed_error_rpm']) <= 0.1


def test_h3_load_step_is_ridden_out_and_estimated():
    """
    §7.6.3 (Figs 7.9-7.11): the 0.45 N m peak, then 0.29 N m at 1000 rpm. Thesis: back
    within 120 ms, the load estimate converges to the applied load. The dip and the angle
    error against the digest's own re-simulation with the same reading of Table 7.2 and
    convention L (digest §6.2 H3 [V]: dip to about 580 rpm, about 40 deg el), not the
    thesis's 780 rpm and 35 deg el, which its hardware (a slower DC-motor load) gave.
    """
    _t, s = _run('h3')
    assert not s['lock_lost']
    assert s['load_recovery_s'] < 0.120
    assert s['final_load_estimate_nm'] == pytest.approx(s['final_load_true_nm'], rel=0.05)
    assert 480.0 < s['speed_dip_rpm'] < 680.0
    assert s['angle_error_max_after_load_deg_el'] < 60.0


def test_h5_sewing_machine_loses_no_steps():
    """
    §7.6.5 (Fig. 7.12): reversals at two ends 90 deg mech apart, more than 20 cycles/s,
    no lost steps, and the turning points only the braking distance beyond the ends:
    (800 rpm)^2 / (2 a), a = 4 A K_m / (J/4), is 3.5 deg (closed form, friction aside).
    """
    from motor_drive.core.metrics import sewing_summary
    trace, _s = _run('h5', run={'duration': 1.0})
    s = sewing_summary(trace)
    assert s['cycles_per_s'] >= 20.0
    assert s['lost_steps'] == 0
    hsm = HybridStepperParams()
    brake = math.degrees((800 * 2 * math.pi / 60) ** 2 / (2 * 4.0 * hsm.K_m / (hsm.J / 4)))
    assert 90.0 < s['upper_turn_deg'][0] and s['upper_turn_deg'][1] < 90.0 + 2 * brake
    assert -2 * brake < s['lower_turn_deg'][0] and s['lower_turn_deg'][1] < 0.0


def test_two_windings_heat_by_R_i_squared():
    """Copper loss of the HSM's two windings is R (i_a^2 + i_b^2), not the 3-phase 3/2 R."""
    from motor_drive.core.motor_instance import ThermalConfig, WindingThermal
    cfg = ThermalConfig(enabled=True, alpha=0.0, heat_capacity=40.0, thermal_resistance=8.0)
    th = WindingThermal(cfg, 0.5, phases=2)
    for _ in range(1000):
        th.advance((3.0, 0.0), 0.01)                 # 10 s at 3 A in winding a
    p = 0.5 * 3.0 ** 2
    tau = cfg.heat_capacity * cfg.thermal_resistance
    expected = cfg.T_ambient + p * cfg.thermal_resistance * (1 - math.exp(-10.0 / tau))
    assert th.T == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize('identification, lost', [(0.1, False), (0.0, True)])
def test_the_real_stepper_runs_at_60_rpm_only_with_its_bridge_identified(identification, lost):
    """
    Persson §7.7's low-speed limit on the real motor (its bridge loses 0.25 V per leg, which
    the drive is not told). With the power-on fit of the bridge the angle error at 60 rpm
    stays below the sweep's 30 deg el; without it, the bridge's error outweighs the small
    EMF and the angle is lost.
    """
    from motor_drive.core.scenario import load_scenario
    from motor_drive.tools.scenarios import resolve_scenario
    from motor_drive.tools.sweep import low_speed_run
    cfg = load_scenario(resolve_scenario('h1'),
                        {'startup': {'bridge_identification': identification}}, 'real_motor')
    r = low_speed_run(cfg, 60.0)
    assert (r['angle_error_max_deg_el'] > 90.0) == lost, r
    if not lost:
        assert r['angle_error_max_deg_el'] < 30.0 and r['speed_min_rpm'] > 30.0, r


def test_h3_on_the_real_motor_profile():
    """
    The plant richer than the EKF's model (second detent harmonic, Coulomb friction, dead
    time, sensor errors, a warm winding; config/profiles/real_motor.yaml): the H3 load step
    is still ridden out within the thesis's 120 ms and the load estimate finds the applied
    load (here with the dry friction the model lacks) within 10 %.
    """
    from motor_drive.core.metrics import summarise_speed
    from motor_drive.core.scenario import load_scenario, run_in_process
    from motor_drive.tools.scenarios import resolve_scenario
    cfg = load_scenario(resolve_scenario('h3'), profile='real_motor')
    assert cfg.plant.ripple_amplitude > 0 and cfg.load.coulomb > 0 and cfg.plant.dead_time > 0
    s = summarise_speed(run_in_process(cfg), 2, cfg.load.step_time)
    assert not s['lock_lost'] and s['load_recovery_s'] < 0.120
    assert s['final_load_estimate_nm'] == pytest.approx(s['final_load_true_nm'], rel=0.10)


def test_a_lost_lock_is_redetected_by_pulses_and_the_speed_comes_back():
    """
    h_redetect: a 180 deg el upset at 1000 rpm is declared, the output goes off, the pulses
    are refused while the rotor still turns and run once it rests, and 1000 rpm comes back.
    """
    from motor_drive.core.scenario import load_scenario, run_in_process
    from motor_drive.tools.scenarios import resolve_scenario
    cfg = load_scenario(resolve_scenario('h_redetect'))
    trace = run_in_process(cfg)
    lost = np.flatnonzero(trace['status'] == 2)
    assert len(lost) and cfg.run.upset_at <= trace['t'][lost[0]] < cfg.run.upset_at + 0.02
    attempts = trace.redetections
    assert attempts[-1][1].ok and all('turning' in r.reason for _k, r in attempts[:-1])
    assert trace['enabled'][-1] == 1 and trace['status'][-1] == 1
    assert trace['v_true'][-1] * 60 / (2 * math.pi) == pytest.approx(1000.0, abs=20.0)


def test_a_scenario_that_names_only_the_motor_gets_the_motors_drive(tmp_path):
    """
    The motor file carries the drive the thesis runs it with (25 kHz, 40 V, the EKF of
    §7.4.2, a monitor in rad/s): a bare scenario on the stepper reaches 1000 rpm without a
    false loss. With the linear motor's monitor (v_max 4 m/s read as 4 rad/s = 38 rpm) it
    would be declared lost on the way.
    """
    path = tmp_path / 'bare.yaml'
    path.write_text('motor_file: sonceboz_6600_20.yaml\n'
                    'run: {name: bare, duration: 0.06, seed: 3, x0: 0.0}\n'
                    'controller: {design: pi_speed, i_max: 4.0}\n'
                    'reference: {kind: step, positions: [0.0, 104.72], t_start: 0.0}\n')
    tr = run_in_process(load_scenario(path))
    assert not np.any(tr['status'] == 2)
    assert tr['v_true'].max() > 0.9 * 104.72


def _h6(psi: float, feedback: str = 'estimate') -> dict:
    """H6 at 1000 rpm and one psi: the powers and efficiency of motor_drive_sweep efficiency."""
    from motor_drive.tools.sweep import efficiency_run
    cfg = load_scenario(resolve_scenario('h6'))
    cfg = dataclasses.replace(cfg, controller=dataclasses.replace(cfg.controller,
                                                                  feedback=feedback))
    return efficiency_run(cfg, psi, 1000.0)


def test_h6_the_efficiency_follows_the_steady_state_of_the_iron_loss_model():
    """
    Configuration (a) on its encoder at 1000 rpm: the time-domain run (plant, current and
    speed loops) gives the efficiency of the algebraic steady state (core.motors.iron_loss)
    to within 0.005 at psi = -60, -30 and 0. With the scenario's assumed R_c and load (iron
    well above copper) the closed form peaks within 10 deg of the thesis's -60 deg el (Fig.
    7.15), near the angle that cancels the d-axis flux; without iron losses at psi = 0.
    """
    from motor_drive.core.control.speed import RPM
    from motor_drive.core.motors.iron_loss import operating_point
    for psi in (-60.0, -30.0, 0.0):
        r = _h6(psi, 'encoder')
        assert r['reached'] and not r['lock_lost']
        assert r['efficiency'] == pytest.approx(r['efficiency_closed_form'], abs=0.005)
    cfg = load_scenario(resolve_scenario('h6'))
    w = 1000 * RPM
    psis = np.arange(-80.0, 1.0)
    eff = [operating_point(cfg.true_motor, cfg.plant.core_loss_resistance, p, w,
                           cfg.load.viscous * w).efficiency for p in psis]
    assert abs(psis[int(np.argmax(eff))] + 60.0) <= 10.0
    # without iron losses (R_c -> infinity) the same motor is best at psi = 0 (thesis [31])
    lossless = [operating_point(cfg.true_motor, 1e12, p, w, cfg.load.viscous * w).efficiency
                for p in psis]
    assert psis[int(np.argmax(lossless))] == 0.0


def test_h6_sensorless_the_best_psi_is_the_thesis_one():
    """The sensorless drive (the thesis's): psi = -60 beats -30 and 0 by > 5 points at 1000 rpm."""
    e = {psi: _h6(psi)['efficiency'] for psi in (-60.0, -30.0, 0.0)}
    assert e[-60.0] > e[-30.0] > e[0.0]
    assert e[-60.0] - e[0.0] > 0.05
