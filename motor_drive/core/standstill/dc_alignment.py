"""
DC alignment, the classical start-up baseline on the ironless motor (Persson §4.9, §6.4.3).

Persson's alternative to placing the glider by hand: "lock the glider by injecting DC in
two phases". A current vector at a known angle pulls the magnet's d axis onto it; once the
glider has settled, theta_e equals that angle. Two steps, 90 deg el apart, avoid the dead
point of a start exactly 180 deg el away (zero force there). The cost is travel and time:
the glider moves up to half a pole period, and on this motor the only damping is the
viscous K_f (damping ratio about 0.03 at 2 A), so it oscillates for seconds.
"""

import dataclasses
import math

from motor_drive.core.config import check_fields, spec
from motor_drive.core.control.pi import PiController
from motor_drive.core.transforms import inverse_clarke

__all__ = ['DcAlignmentConfig', 'DcAlignmentResult', 'DcAligner', 'align']


@dataclasses.dataclass(frozen=True)
class DcAlignmentConfig:
    """Current, angles and timing of the two-step DC alignment."""

    current: float = dataclasses.field(default=2.0, metadata=spec('A', gt=0.0, le=100.0))
    angle_1: float = dataclasses.field(default=math.pi / 2, metadata=spec(
        'rad', ge=-10.0, le=10.0, doc='electrical angle of the first current vector'))
    angle_2: float = dataclasses.field(default=0.0, metadata=spec(
        'rad', ge=-10.0, le=10.0, doc='final angle: theta_e after alignment'))
    step_time: float = dataclasses.field(default=1.5, metadata=spec(
        's', gt=0.0, le=100.0, doc='duration of each step'))
    ramp_time: float = dataclasses.field(default=0.2, metadata=spec(
        's', ge=0.0, le=100.0, doc='current ramp at the start of each step'))
    current_bandwidth: float = dataclasses.field(default=3000.0, metadata=spec(
        'rad/s', gt=0.0, le=1e5))

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class DcAlignmentResult:
    """What the alignment knows afterwards and what it cost."""

    theta_e: float           # assumed electrical angle after alignment (rad)
    travel: float            # largest excursion from the start position (m)
    duration: float          # s
    peak_current: float      # largest phase current (A)


class DcAligner:
    """
    The two steps, one sample per ``step``: PI current control in alpha/beta towards a
    current vector at angle_1, then at angle_2 (each ramped over ramp_time).

    Runs in-process (``align``) and in the standstill_detector node alike.
    """

    def __init__(self, cfg: DcAlignmentConfig, model, T_s: float) -> None:
        self.cfg = cfg
        w = cfg.current_bandwidth
        self.pis = [PiController(model.L * w, model.R * w, T_s, 2 * cfg.current)
                    for _ in range(2)]
        self.T_s = T_s
        self.n_step = int(round(cfg.step_time / T_s))
        self.n_ramp = max(int(round(cfg.ramp_time / T_s)), 1)
        self.samples = 0

    @property
    def done(self) -> bool:
        return self.samples >= 2 * self.n_step

    @property
    def theta_e(self) -> float:
        """The electrical angle once aligned (rad, in [0, 2 pi))."""
        return self.cfg.angle_2 % (2 * math.pi)

    def step(self, i_ab) -> tuple:
        """Return the alpha/beta voltage of this sample from the measured currents."""
        k = self.samples % self.n_step
        angle = self.cfg.angle_1 if self.samples < self.n_step else self.cfg.angle_2
        i_ref = self.cfg.current * min(1.0, (k + 1) / self.n_ramp)
        ref = (i_ref * math.cos(angle), i_ref * math.sin(angle))
        self.samples += 1
        return tuple(pi.output(r - i, False) for pi, r, i in zip(self.pis, ref, i_ab))


def align(plant, cfg: DcAlignmentConfig, model) -> DcAlignmentResult:
    """
    Run the two steps on ``plant`` (a SimulatedPlant).

    ``model`` is the drive's LinearPmsmParams (R, L for the PI). Returns the result with
    travel and peak current from the plant's truth; the plant is left at rest with the
    output applied at the final angle.
    """
    aligner = DcAligner(cfg, model, plant.inverter.T_s)
    x_start = plant.x[3]
    travel = peak = 0.0
    while not aligner.done:
        plant.apply(aligner.step(plant.measure().i_ab), True)
        plant.advance()
        travel = max(travel, abs(plant.x[3] - x_start))
        peak = max(peak, max(abs(i) for i in inverse_clarke(plant.x[0], plant.x[1])))
    return DcAlignmentResult(theta_e=aligner.theta_e, travel=travel,
                             duration=aligner.samples * aligner.T_s, peak_current=peak)
