"""Vibration and drilling metrics of a :class:`~drill_env.simulator.Trajectory` (SI units).

Stick-slip metrics skip a start-up transient (``transient_s``, default
:func:`default_transient_s`: a third of the run, at most 60 s), since the paper's start from
rest is a wind-up, not the limit cycle. Bounce metrics use the whole run by default
(``transient_s = 0``), as the paper's largest negative displacements are read off whole runs
(e.g. at t = 3.02 s in Fig. 13(a)).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .kernel import ONSET_ARM_FRACTION
from .simulator import Trajectory

__all__ = [
    "default_transient_s",
    "stick_onset_times",
    "stick_slip_frequency",
    "spectral_peak_frequency",
    "severity_index",
    "stick_slip_severity",
    "stuck_fraction",
    "bounce_area",
    "max_negative_displacement",
    "SECONDS_PER_HOUR",
    "rop_m_h",
    "rate_of_penetration",
    "mechanical_specific_energy",
    "interval_mse",
    "Summary",
    "summarize",
]


def default_transient_s(traj: Trajectory) -> float:
    """Default start-up transient skipped by stick-slip metrics: min(60 s, duration / 3)."""
    return min(60.0, float(traj.t_s[-1]) / 3.0)


def _window(traj: Trajectory, transient_s: float | None) -> np.ndarray:
    t0 = default_transient_s(traj) if transient_s is None else float(transient_s)
    if not math.isfinite(t0) or t0 < 0 or t0 >= traj.t_s[-1]:
        raise ValueError(f"transient_s must be in [0, {traj.t_s[-1]:g}) s, got {transient_s!r}")
    return traj.t_s > t0


def stick_onset_times(traj: Trajectory, transient_s: float | None = None) -> np.ndarray:
    """Times (s) at which a stick-slip cycle's stick begins, after the transient.

    A rising edge of ``stuck`` counts when the bit has turned faster than
    :data:`~drill_env.kernel.ONSET_ARM_FRACTION` x the rotary-table speed since the last counted
    one (from the start of the run): the kernel's definition of ``ST.ONSETS``, here on the
    sampled record (a stick or a speed peak shorter than a sample is not seen).
    """
    m = _window(traj, transient_s)
    stuck = traj.stuck > 0.5
    edges = np.flatnonzero(stuck[1:] & ~stuck[:-1]) + 1
    fast = np.concatenate(([0], np.cumsum(traj.bit_speed_rad_s > ONSET_ARM_FRACTION * traj.table_speed_rad_s)))
    counted = []
    last = 0
    for k in edges:
        if fast[k] > fast[last]:  # a fast sample in [last, k)
            counted.append(k)
            last = k
    idx = np.asarray(counted, dtype=np.int64)
    t = traj.t_s[idx]
    return t[m[idx]]


def stick_slip_frequency(traj: Trajectory, transient_s: float | None = None) -> float:
    """Stick-slip frequency, Hz: stick onsets per second after the transient.

    Computed as (number of onset intervals) / (time from first to last onset), which does
    not depend on where the window cuts the cycle. 0.0 with fewer than two onsets.
    """
    t = stick_onset_times(traj, transient_s)
    if t.size < 2:
        return 0.0
    return float((t.size - 1) / (t[-1] - t[0]))


def spectral_peak_frequency(traj: Trajectory, transient_s: float | None = None, f_min_hz: float = 0.01) -> float:
    """Frequency (Hz) of the largest peak of the bit-speed spectrum above ``f_min_hz``.

    The cross-check of :func:`stick_slip_frequency` (Hann-windowed periodogram of the
    de-meaned bit speed after the transient).
    """
    m = _window(traj, transient_s)
    w = traj.bit_speed_rad_s[m]
    if w.size < 8:
        return 0.0
    w = (w - w.mean()) * np.hanning(w.size)
    n = int(2 ** math.ceil(math.log2(w.size * 4)))
    spec = np.abs(np.fft.rfft(w, n)) ** 2
    f = np.fft.rfftfreq(n, traj.sample_dt_s)
    ok = f >= f_min_hz
    if not np.any(ok) or spec[ok].max() <= 0:
        return 0.0
    return float(f[ok][np.argmax(spec[ok])])


def severity_index(om_max: np.ndarray | float, om_min: np.ndarray | float, om_mean: np.ndarray | float) -> np.ndarray:
    """SSI = (max - min bit speed) / (2 x mean bit speed), elementwise; 0 where the mean is not
    positive (the bit did not turn forward on average: no stick-slip cycle to measure). The one
    definition behind :func:`stick_slip_severity` and the env's episode metric ``ssi``."""
    om_mean = np.asarray(om_mean, dtype=float)
    pos = om_mean > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        ssi = np.where(pos, (np.asarray(om_max) - np.asarray(om_min)) / (2 * np.where(pos, om_mean, 1.0)), 0.0)
    return np.where(np.isfinite(ssi), ssi, 0.0)


def stick_slip_severity(traj: Trajectory, transient_s: float | None = None) -> float:
    """SSI (:func:`severity_index`) of bit speed after the transient (>= 1: the bit stops)."""
    w = traj.bit_speed_rad_s[_window(traj, transient_s)]
    return float(severity_index(w.max(), w.min(), w.mean()))


def stuck_fraction(traj: Trajectory, transient_s: float | None = None) -> float:
    """Fraction of time (after the transient) the bit is stuck."""
    return float(np.mean(traj.stuck[_window(traj, transient_s)] > 0.5))


def bounce_area(traj: Trajectory, transient_s: float = 0.0) -> float:
    """Bounce area: integral of max(0, -s0 - x) dt over the window, m s (the paper's Fig. 16)."""
    m = _window(traj, transient_s)
    excess = np.maximum(0.0, -traj.profile_amplitude_m - traj.x_m[m])
    return float(excess.sum() * traj.sample_dt_s)


def max_negative_displacement(traj: Trajectory, transient_s: float = 0.0) -> float:
    """Largest negative displacement min(x) over the window, m (bounce if <= -s0)."""
    return float(traj.x_m[_window(traj, transient_s)].min())


SECONDS_PER_HOUR = 3600.0
"""Seconds per hour: rates of penetration are reported in m/h."""


def rop_m_h(drilled_m, time_s):
    """Rate of penetration, m/h, of ``drilled_m`` metres drilled in ``time_s`` seconds (floats or
    arrays; no clamp: callers that want ROP >= 0 clamp)."""
    return drilled_m / time_s * SECONDS_PER_HOUR


def rate_of_penetration(traj: Trajectory, transient_s: float | None = None) -> float:
    """Mean rate of penetration after the transient, m/h (progression of the cut hole bottom,
    which is monotone; the bit's own depth adds its bounded vibration x)."""
    m = np.flatnonzero(_window(traj, transient_s))
    i0, i1 = m[0], m[-1]
    dt = traj.t_s[i1] - traj.t_s[i0]
    if dt <= 0:
        return 0.0
    return float(rop_m_h(traj.hole_depth_m[i1] - traj.hole_depth_m[i0], dt))


def mechanical_specific_energy(traj: Trajectory, transient_s: float | None = None) -> float:
    """Teale's mechanical specific energy, Pa: mean(F)/A + mean(T_bit * omega)/(A * ROP).

    A = pi a^2 is the bit area. ``inf`` when the bit does not progress.
    """
    m = _window(traj, transient_s)
    a = traj.params.rock.bit_radius_m
    area = math.pi * a * a
    rop = rate_of_penetration(traj, transient_s) / SECONDS_PER_HOUR
    power = float(np.mean(traj.torque_on_bit_n_m[m] * traj.bit_speed_rad_s[m]))
    if rop <= 0:
        return math.inf
    return float(np.mean(traj.bit_force_n[m]) / area + power / (area * rop))


def interval_mse(f_int_n_s, bit_work_j, drilled_m, time_s, area_m2) -> np.ndarray | float:
    """Teale's MSE (Pa) of interval sums, elementwise: mean bit force / A + bit work / (A drilled),
    with ``f_int_n_s`` the time integral of the bit force and ``drilled_m`` the hole deepening over
    ``time_s``; inf where nothing was drilled. The one formula behind the studies' tables
    (:mod:`drill_env.dynamics`), the env's episode metric ``mse_pa`` and its MSE reward term.

    On five floats (the single env's path) it computes on Python floats, bit for bit the array
    value, and raises ``ZeroDivisionError`` where numpy would divide by zero."""
    if (isinstance(drilled_m, float) and isinstance(f_int_n_s, float) and isinstance(bit_work_j, float)
            and isinstance(time_s, float) and isinstance(area_m2, float)):
        return f_int_n_s / time_s / area_m2 + bit_work_j / (area_m2 * drilled_m) if drilled_m > 0 else math.inf
    drilled = np.asarray(drilled_m, dtype=float)
    cut = drilled > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(cut, f_int_n_s / time_s / area_m2 + bit_work_j / (area_m2 * np.where(cut, drilled, 1.0)), np.inf)


@dataclass(frozen=True)
class Summary:
    """All metrics of one run (units in the names)."""

    frequency_hz: float
    spectral_frequency_hz: float
    ssi: float
    stuck_fraction: float
    stick_onsets: int
    peak_bit_speed_ratio: float
    bounce_area_m_s: float
    max_negative_displacement_m: float
    rop_m_h: float
    mse_pa: float
    mean_bit_speed_rad_s: float

    def as_dict(self) -> dict[str, float]:
        """Plain dict (JSON-ready)."""
        return asdict(self)


def summarize(traj: Trajectory, transient_s: float | None = None, bounce_transient_s: float = 0.0) -> Summary:
    """Every metric of the run; stick-slip ones after ``transient_s``, bounce ones after ``bounce_transient_s``."""
    m = _window(traj, transient_s)
    table = float(np.mean(traj.table_speed_rad_s[m]))
    w = traj.bit_speed_rad_s[m]
    return Summary(
        frequency_hz=stick_slip_frequency(traj, transient_s),
        spectral_frequency_hz=spectral_peak_frequency(traj, transient_s),
        ssi=stick_slip_severity(traj, transient_s),
        stuck_fraction=stuck_fraction(traj, transient_s),
        stick_onsets=int(stick_onset_times(traj, transient_s).size),
        peak_bit_speed_ratio=float(w.max() / table) if table > 0 else math.inf,
        bounce_area_m_s=bounce_area(traj, bounce_transient_s),
        max_negative_displacement_m=max_negative_displacement(traj, bounce_transient_s),
        rop_m_h=rate_of_penetration(traj, transient_s),
        mse_pa=mechanical_specific_energy(traj, transient_s),
        mean_bit_speed_rad_s=float(w.mean()),
    )
