"""The paper reproduction: every study of Sections 4-6 of the source paper, and a verdict
on each of its checkable claims (``shared/paper/claims.json``, shipped as ``drill_env/data/claims.json``).

Pure functions, no file output (``evaluate.py`` writes the files, :mod:`drill_env.plots`
draws the figures):

* :func:`study_config` -> :class:`StudyConfig` (durations, step, sweep points; ``quick``
  gives a short, reduced set for tests whose numbers are *not* the report's);
* :func:`run_studies` -> :class:`PaperRun` (JSON-ready ``results`` plus the trajectories
  the figures need);
* :func:`evaluate_claims` -> one dict per claim (id, paper value, model value, verdict, reason);
* :func:`render_report` -> the Markdown report.

Units: SI throughout (m, s, N, rad, rad/s, Hz, m s for bounce areas), ROP in m/h, MSE in Pa.

Verdict rules (applied by :func:`evaluate_claims`, each restated in the claim's reason):

* a paper number is reproduced if the model's number is within +-20 % of it (``REL_TOL``);
* a claim with several parts (a number and a qualitative statement) needs every part;
* "X falls / rises with Y" over a sweep: Spearman rank correlation <= -0.6 / >= +0.6
  (``RANK_TOL``), unless the claim says "strictly", then strict monotonicity;
* stick-slip is present in a run when the bit sticks at least twice after the transient
  (stick-slip frequency > 0); the frequency of a run without stick-slip is 0 and is left out
  of frequency trends (such rows are named in the reason);
* bit bounce: x <= -s0 = -1 mm at some time of the (whole) run.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from importlib import resources
from typing import Any

import numpy as np
from scipy.stats import spearmanr

from .io import write_text_atomic
from .metrics import summarize
from .params import ModelParams, MudParams, OperatingPoint, RockBitParams, StringParams, TopDriveParams
from .pipes import PIPE_NAMES
from .simulator import DEFAULT_DT_S, Trajectory, simulate

__all__ = [
    "REL_TOL",
    "RANK_TOL",
    "STUDY_KEYS",
    "STUDY_TITLES",
    "StudyConfig",
    "PaperRun",
    "load_claims",
    "study_config",
    "run_studies",
    "evaluate_claims",
    "claim_counts",
    "parameter_summary",
    "render_report",
    "sweep_findings",
    "write_text_atomic",
    "speed_label",
]

PI = math.pi
REL_TOL = 0.20
"""Relative tolerance for a paper number to count as reproduced (+-20 %)."""
RANK_TOL = 0.6
"""|Spearman rho| needed for a sweep trend to count as a trend."""

STUDY_KEYS: tuple[str, ...] = (
    "frequency_vs_length",
    "frequency_vs_speed",
    "frequency_vs_pipe",
    "frequency_vs_wob",
    "bounce_vs_length",
    "bounce_vs_speed",
    "bounce_vs_pipe",
    "bounce_vs_wob",
)
"""The swept studies, the keys of ``results`` that hold a list of rows."""

ROW_METRICS: tuple[str, ...] = (
    "frequency_hz",
    "spectral_frequency_hz",
    "ssi",
    "stuck_fraction",
    "stick_onsets",
    "peak_bit_speed_ratio",
    "max_negative_displacement_m",
    "bounce_area_m_s",
    "bounce_time_fraction",
    "bounce_events",
    "late_bounce_area_m_s",
    "time_of_max_negative_displacement_s",
    "first_slip_s",
    "rop_m_h",
    "mse_pa",
    "mean_bit_speed_rad_s",
    "stick_slip",
    "bounce",
)
"""Metrics carried by every row (see :func:`case_metrics`)."""

_SWEEP_VALUE_KEY = {
    "length": "length_m",
    "speed": "table_speed_rad_s",
    "pipe": "pipe",
    "wob": "wob_n",
}


def speed_label(omega_rad_s: float) -> str:
    """A table speed as the paper writes it, e.g. ``"4pi/3"`` (falls back to ``"%.3f"``)."""
    k = omega_rad_s / (PI / 3)
    if abs(k - round(k)) < 1e-3 and round(k) > 0:
        n = int(round(k))
        if n % 3 == 0:
            return "pi" if n == 3 else f"{n // 3}pi"
        return "pi/3" if n == 1 else f"{n}pi/3"
    if abs(omega_rad_s / PI - 1.5) < 1e-3:
        return "1.5pi"
    return f"{omega_rad_s:.3f}"


# --------------------------------------------------------------------------------------------
# Claims of the paper (a copy of claims.json's "claims" list, so a fresh clone is self-contained)
# --------------------------------------------------------------------------------------------




def load_claims(path: str | os.PathLike[str] | None = None) -> list[dict[str, Any]]:
    """The paper's claims: the packaged copy (``drill_env/data/claims.json``), or the ``claims``
    list of a claims.json at ``path``.

    Raises:
        ValueError: the file has no ``claims`` list or an entry lacks ``id``/``section``/``claim``.
    """
    if path is None:
        data = json.loads(resources.files("drill_env").joinpath("data", "claims.json").read_text(encoding="utf-8"))
        path = "drill_env/data/claims.json"
    else:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    claims = data.get("claims") if isinstance(data, dict) else None
    if not isinstance(claims, list):
        raise ValueError(f"{path}: expected a JSON object with a 'claims' list")
    for c in claims:
        for k in ("id", "section", "claim"):
            if not isinstance(c, dict) or k not in c:
                raise ValueError(f"claims: every entry needs {k!r}; bad entry {c!r:.80}")
    return claims


# --------------------------------------------------------------------------------------------
# Study configuration and running
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StudyConfig:
    """Durations (s), step (s) and sweep points of the paper studies.

    Attributes:
        stick_slip_s: simulated time of each stick-slip run (Tables 4, 5, Table 8 pipes, WOB
            sweep), s; runs start from rest, stick-slip metrics skip min(60 s, T/3).
        phase_portrait_s: simulated time of the Table 2 run (Figs. 4-7; the paper's 600 s
            phase portrait), s.
        bounce_s: simulated time of each bounce run (Table 3, Tables 6, 7, Section 6.2), s;
            bounce metrics use the whole run.
        dt_s: fixed integration step, s.
        sample_dt_s: output sampling interval, s.
        lengths_m: pipe lengths l_d of Tables 4 and 6, m.
        speeds_rad_s: table speeds of Tables 5 and 7, rad/s.
        pipes: Table 8 model names.
        wobs_n: WOB sweep of Section 6, N.
        quick: True for the reduced test/CI set (its numbers are not the report's).
    """

    stick_slip_s: float = 300.0
    phase_portrait_s: float = 600.0
    bounce_s: float = 100.0
    dt_s: float = DEFAULT_DT_S
    sample_dt_s: float = 0.01
    lengths_m: tuple[float, ...] = (1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0)
    speeds_rad_s: tuple[float, ...] = tuple(k * PI / 3 for k in range(2, 8))
    pipes: tuple[str, ...] = PIPE_NAMES
    wobs_n: tuple[float, ...] = tuple(1e4 * k for k in range(1, 8))
    quick: bool = False

    def conditions(self) -> dict[str, dict[str, Any]]:
        """The operating conditions and durations of every study (JSON-ready, SI units)."""
        ss = {"start": "rest", "duration_s": self.stick_slip_s, "stick_slip_transient_s": min(60.0, self.stick_slip_s / 3)}
        bb = {"start": "rest", "duration_s": self.bounce_s, "bounce_window": "whole run"}
        common = {"dt_s": self.dt_s, "sample_dt_s": self.sample_dt_s}
        return {
            "table2": {"wob_n": 4e4, "length_m": 4000.0, "table_speed_rad_s": PI / 3, "pipe": "5 b",
                       "start": "rest", "duration_s": self.phase_portrait_s,
                       "stick_slip_transient_s": min(60.0, self.phase_portrait_s / 3), **common},
            "table3": {"wob_n": 1e4, "length_m": 4000.0, "table_speed_rad_s": 1.5 * PI, "pipe": "5 b", **bb, **common},
            "frequency_vs_length": {"source": "Table 4", "wob_n": 4e4, "table_speed_rad_s": PI, "pipe": "5 b",
                                    "length_m": list(self.lengths_m), **ss, **common},
            "frequency_vs_speed": {"source": "Table 5", "wob_n": 4e4, "length_m": 7000.0, "pipe": "5 b",
                                   "table_speed_rad_s": list(self.speeds_rad_s), **ss, **common},
            "frequency_vs_pipe": {"source": "Section 6.1 / Fig. 17", "wob_n": 4e4, "table_speed_rad_s": PI,
                                  "length_m": 6000.0, "pipe": list(self.pipes), **ss, **common},
            "frequency_vs_wob": {"source": "Section 6.1 / Fig. 18", "table_speed_rad_s": PI, "length_m": 6000.0,
                                 "pipe": "5 b", "wob_n": list(self.wobs_n), **ss, **common},
            "bounce_vs_length": {"source": "Table 6 / Fig. 13", "wob_n": 1e4, "table_speed_rad_s": PI / 3,
                                 "pipe": "5 b", "length_m": list(self.lengths_m), **bb, **common},
            "bounce_vs_speed": {"source": "Table 7 / Figs. 15-16", "wob_n": 1e4, "length_m": 1000.0, "pipe": "5 b",
                                "table_speed_rad_s": list(self.speeds_rad_s), **bb, **common},
            "bounce_vs_pipe": {"source": "Section 6.2 / Fig. 19, Fig. 15(f) conditions", "wob_n": 1e4,
                               "length_m": 1000.0, "table_speed_rad_s": 7 * PI / 3, "pipe": list(self.pipes),
                               **bb, **common},
            "bounce_vs_wob": {"source": "Section 6.2 / Fig. 20, Fig. 15(f) conditions", "length_m": 1000.0,
                              "table_speed_rad_s": 7 * PI / 3, "pipe": "5 b", "wob_n": list(self.wobs_n),
                              **bb, **common},
        }


def study_config(quick: bool = False, dt_s: float = DEFAULT_DT_S, sample_dt_s: float = 0.01) -> StudyConfig:
    """The paper's study set (``quick=False``) or a reduced, short one for tests/CI.

    ``quick``: 120 s stick-slip and phase-portrait runs, 50 s bounce runs, three points per
    sweep. Claims whose conditions are not run are reported as not evaluated (False).

    Raises:
        ValueError: ``dt_s`` outside [1e-5, 0.01] s or ``sample_dt_s`` outside [dt_s, 1] s.
    """
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and 1e-5 <= dt_s <= 0.01):
        raise ValueError(f"dt_s must be in [1e-05, 0.01] s, got {dt_s!r}")
    if not (isinstance(sample_dt_s, (int, float)) and math.isfinite(sample_dt_s) and dt_s <= sample_dt_s <= 1.0):
        raise ValueError(f"sample_dt_s must be in [dt_s = {dt_s:g}, 1] s, got {sample_dt_s!r}")
    if not quick:
        return StudyConfig(dt_s=float(dt_s), sample_dt_s=float(sample_dt_s))
    return StudyConfig(
        stick_slip_s=120.0,
        phase_portrait_s=120.0,
        bounce_s=50.0,
        dt_s=float(dt_s),
        sample_dt_s=float(sample_dt_s),
        lengths_m=(1000.0, 3000.0, 6000.0),
        speeds_rad_s=(2 * PI / 3, 4 * PI / 3, 7 * PI / 3),
        pipes=("4 1/2 a", "5 b", "6 5/8 b"),
        wobs_n=(1e4, 4e4, 7e4),
        quick=True,
    )


@dataclass(frozen=True)
class Case:
    """One simulation of a study: where its row goes, its inputs and its duration (s)."""

    study: str
    value_key: str
    value: Any
    params: ModelParams
    op: OperatingPoint
    duration_s: float


@dataclass
class PaperRun:
    """Output of :func:`run_studies`.

    Attributes:
        results: JSON-ready dict: ``parameters``, ``conditions``, ``table2``, ``table3`` and a
            list of rows per key of :data:`STUDY_KEYS`.
        traces: trajectories for the figures: ``"table2"``, ``"table3"`` and
            ``(study, value)`` pairs for ``bounce_vs_length``, ``bounce_vs_speed`` and
            ``frequency_vs_length``.
        config: the :class:`StudyConfig` used.
    """

    results: dict[str, Any]
    traces: dict[Any, Trajectory] = field(default_factory=dict)
    config: StudyConfig = field(default_factory=StudyConfig)


def _finite(v: Any) -> Any:
    """JSON-safe number: non-finite floats become None (documented in the report)."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(float(v)) else None
    return v


def case_metrics(traj: Trajectory) -> dict[str, Any]:
    """Every metric of a run (JSON-ready, SI units; non-finite values become None).

    The :class:`~drill_env.metrics.Summary` fields plus:

    * ``bounce_time_fraction``: fraction of the whole run with x <= -s0;
    * ``bounce_events``: number of downward crossings of x = -s0 over the whole run;
    * ``late_bounce_area_m_s``: bounce area over the second half of the run only (m s): 0 when
      the bounce is a start-up transient that dies out;
    * ``time_of_max_negative_displacement_s``: time of min x, s;
    * ``first_slip_s``: time at which the bit first leaves the initial stick, s (0 if it never
      sticks at the start, None if it never slips);
    * ``stick_slip``: at least two stick onsets after the transient (frequency > 0);
    * ``bounce``: min x <= -s0 over the whole run.
    """
    s = summarize(traj)
    d: dict[str, Any] = {k: _finite(v) for k, v in s.as_dict().items()}
    s0 = traj.profile_amplitude_m
    below = traj.x_m <= -s0
    d["bounce_time_fraction"] = float(np.mean(below))
    d["bounce_events"] = int(np.count_nonzero(below[1:] & ~below[:-1]) + int(below[0]))
    late = traj.t_s >= traj.t_s[-1] / 2
    d["late_bounce_area_m_s"] = float(np.maximum(0.0, -s0 - traj.x_m[late]).sum() * traj.sample_dt_s)
    d["time_of_max_negative_displacement_s"] = float(traj.t_s[int(np.argmin(traj.x_m))])
    free = np.flatnonzero(traj.stuck < 0.5)
    d["first_slip_s"] = float(traj.t_s[free[0]]) if free.size else None
    d["stick_slip"] = bool(s.frequency_hz > 0)
    d["bounce"] = bool(s.max_negative_displacement_m <= -s0)
    return d


def _cases(cfg: StudyConfig) -> list[Case]:
    """Every swept case of the study set, in STUDY_KEYS order."""
    out: list[Case] = []
    ss, bb = cfg.stick_slip_s, cfg.bounce_s
    for L in cfg.lengths_m:
        out.append(Case("frequency_vs_length", "length_m", L, ModelParams.paper(L), OperatingPoint(4e4, PI), ss))
    for w in cfg.speeds_rad_s:
        out.append(Case("frequency_vs_speed", "table_speed_rad_s", w, ModelParams.paper(7000.0), OperatingPoint(4e4, w), ss))
    for p in cfg.pipes:
        out.append(Case("frequency_vs_pipe", "pipe", p, ModelParams.paper(6000.0, p), OperatingPoint(4e4, PI), ss))
    for f in cfg.wobs_n:
        out.append(Case("frequency_vs_wob", "wob_n", f, ModelParams.paper(6000.0), OperatingPoint(f, PI), ss))
    for L in cfg.lengths_m:
        out.append(Case("bounce_vs_length", "length_m", L, ModelParams.paper(L), OperatingPoint(1e4, PI / 3), bb))
    for w in cfg.speeds_rad_s:
        out.append(Case("bounce_vs_speed", "table_speed_rad_s", w, ModelParams.paper(1000.0), OperatingPoint(1e4, w), bb))
    for p in cfg.pipes:
        out.append(Case("bounce_vs_pipe", "pipe", p, ModelParams.paper(1000.0, p), OperatingPoint(1e4, 7 * PI / 3), bb))
    for f in cfg.wobs_n:
        out.append(Case("bounce_vs_wob", "wob_n", f, ModelParams.paper(1000.0), OperatingPoint(f, 7 * PI / 3), bb))
    return out


_TRACED_STUDIES = ("frequency_vs_length", "bounce_vs_length", "bounce_vs_speed")


def run_studies(cfg: StudyConfig | None = None, progress: bool = True) -> PaperRun:
    """Run the Table 2 and Table 3 cases and every sweep of :data:`STUDY_KEYS`.

    Deterministic (no randomness anywhere). ``progress`` shows a tqdm bar on stderr.

    Raises:
        drill_env.SimulationError: a run blew up (try a smaller ``dt_s``).
    """
    from tqdm import tqdm

    cfg = study_config() if cfg is None else cfg
    cases = _cases(cfg)
    results: dict[str, Any] = {
        "mode": "quick" if cfg.quick else "full",
        "parameters": parameter_summary(),
        "conditions": cfg.conditions(),
    }
    traces: dict[Any, Trajectory] = {}
    with tqdm(total=len(cases) + 2, desc="paper studies", unit="run", disable=not progress, file=None) as bar:
        t2 = simulate(ModelParams.paper(4000.0), OperatingPoint(4e4, PI / 3), cfg.phase_portrait_s,
                      dt_s=cfg.dt_s, sample_dt_s=cfg.sample_dt_s)
        traces["table2"] = t2
        results["table2"] = {**case_metrics(t2), **_limit_cycle(t2)}
        bar.update()
        t3 = simulate(ModelParams.paper(4000.0), OperatingPoint(1e4, 1.5 * PI), cfg.bounce_s,
                      dt_s=cfg.dt_s, sample_dt_s=cfg.sample_dt_s)
        traces["table3"] = t3
        results["table3"] = case_metrics(t3)
        bar.update()
        for key in STUDY_KEYS:
            results[key] = []
        for c in cases:
            bar.set_postfix_str(f"{c.study} {c.value if isinstance(c.value, str) else f'{c.value:g}'}")
            tr = simulate(c.params, c.op, c.duration_s, dt_s=cfg.dt_s, sample_dt_s=cfg.sample_dt_s)
            row: dict[str, Any] = {c.value_key: c.value}
            if c.value_key == "table_speed_rad_s":
                row["table_speed_label"] = speed_label(c.value)
            row.update(case_metrics(tr))
            results[c.study].append(row)
            if c.study in _TRACED_STUDIES:
                traces[(c.study, c.value)] = tr
            bar.update()
    return PaperRun(results=results, traces=traces, config=cfg)


def _limit_cycle(traj: Trajectory) -> dict[str, Any]:
    """Boundedness of the torsional cycle: twist (phi_rt - phi, rad) range in the middle and
    last third of the run, stick onsets in each, and the spread of the stick-slip period."""
    t = traj.t_s
    T = float(t[-1])
    twist = traj.table_angle_rad - traj.phi_rad
    mid = (t >= T / 3) & (t < 2 * T / 3)
    last = t >= 2 * T / 3
    stuck = traj.stuck > 0.5
    onset = np.zeros_like(stuck)
    onset[1:] = stuck[1:] & ~stuck[:-1]
    on_t = t[onset & (t >= T / 3)]
    periods = np.diff(on_t)
    return {
        "twist_mid_min_rad": float(twist[mid].min()),
        "twist_mid_max_rad": float(twist[mid].max()),
        "twist_last_min_rad": float(twist[last].min()),
        "twist_last_max_rad": float(twist[last].max()),
        "onsets_mid": int(np.count_nonzero(onset & mid)),
        "onsets_last": int(np.count_nonzero(onset & last)),
        "period_mean_s": float(periods.mean()) if periods.size else None,
        "period_cv": float(periods.std() / periods.mean()) if periods.size > 1 else None,
        "min_bit_speed_last_rad_s": float(traj.bit_speed_rad_s[last].min()),
    }


def parameter_summary() -> dict[str, Any]:
    """Key defaults and derived quantities (docs/model.md has the formulation), JSON-ready.

    ``derived_vs_length``: :meth:`ModelParams.derived` of pipe "5 b" at 1000-7000 m;
    ``derived_vs_pipe``: of every Table 8 pipe at 6000 m; the dataclass defaults of
    :class:`RockBitParams`, :class:`StringParams`, :class:`MudParams`, :class:`TopDriveParams`.
    """

    def der(p: ModelParams) -> dict[str, float]:
        d = {k: float(v) for k, v in asdict(p.derived()).items()}
        d["torsional_frequency_hz"] = p.derived().torsional_frequency_hz
        d["axial_frequency_rad_s"] = math.sqrt((d["axial_stiffness_n_m"] + p.rock.rock_stiffness_n_m) / d["axial_mass_kg"])
        return d

    return {
        "rock_bit": {k: _finite(v) for k, v in asdict(RockBitParams()).items()},
        "string": {k: _finite(v) for k, v in asdict(StringParams()).items()},
        "mud": asdict(MudParams()),
        "top_drive": {k: _finite(v) for k, v in asdict(TopDriveParams()).items()},
        "derived_vs_length": [{"length_m": L, **der(ModelParams.paper(L))} for L in range(1000, 8000, 1000)],
        "derived_vs_pipe": [{"pipe": p, **der(ModelParams.paper(6000.0, p))} for p in PIPE_NAMES],
        "formulation": "docs/model.md",
    }


# --------------------------------------------------------------------------------------------
# Claim verdicts
# --------------------------------------------------------------------------------------------


class _NotRun(LookupError):
    """A condition the claim needs was not run (e.g. in --quick mode)."""


def _row(results: dict[str, Any], study: str, key: str, value: Any) -> dict[str, Any]:
    for r in results.get(study, []):
        v = r[key]
        if (isinstance(value, str) and v == value) or (not isinstance(value, str) and abs(float(v) - value) <= 1e-6 * max(1.0, abs(value))):
            return r
    raise _NotRun(f"{study} has no row with {key} = {value}")


def _rows(results: dict[str, Any], study: str, key: str, values: Iterable[Any]) -> list[dict[str, Any]]:
    return [_row(results, study, key, v) for v in values]


def _rel(model: float | None, paper: float) -> float:
    """Relative deviation (model - paper) / |paper| (inf when the model has no number)."""
    if model is None or not math.isfinite(model):
        return math.inf
    return (model - paper) / abs(paper)


def _within(model: float | None, paper: float, tol: float = REL_TOL) -> bool:
    return abs(_rel(model, paper)) <= tol


def _pct(model: float | None, paper: float) -> str:
    r = _rel(model, paper)
    return "no model number" if not math.isfinite(r) else f"model/paper = {model / paper:.2f}"


def _rho(x: Sequence[float], y: Sequence[float]) -> float:
    """Spearman rank correlation; 0 for fewer than three points or a constant series."""
    if len(x) < 3 or len(set(np.round(np.asarray(y, float), 12))) < 2:
        return 0.0
    r = float(spearmanr(x, y).statistic)
    return 0.0 if not math.isfinite(r) else r


def _mm(x_m: float) -> str:
    return f"{1e3 * x_m:.2f} mm"


def _hz(f: float | None) -> str:
    return "none" if not f else f"{f:.4f} Hz"


_PIPE_PAIRS = (("4 1/2 a", "4 1/2 b"), ("5 a", "5 b"), ("5 1/2 a", "5 1/2 b"), ("6 5/8 a", "6 5/8 b"))
_SPEEDS6 = tuple(k * PI / 3 for k in range(2, 8))
_LENGTHS6 = tuple(1000.0 * k for k in range(1, 7))
_WOBS7 = tuple(1e4 * k for k in range(1, 8))

Verdict = dict[str, Any]
_EVALUATORS: dict[str, Callable[[dict[str, Any]], Verdict]] = {}


def _claim(cid: str) -> Callable[[Callable[[dict[str, Any]], Verdict]], Callable[[dict[str, Any]], Verdict]]:
    def deco(fn: Callable[[dict[str, Any]], Verdict]) -> Callable[[dict[str, Any]], Verdict]:
        _EVALUATORS[cid] = fn
        return fn

    return deco


def _v(model_value: Any, reproduced: bool, reason: str, unit: str | None = None) -> Verdict:
    out: Verdict = {"model_value": _finite(model_value), "reproduced": bool(reproduced), "reason": reason}
    if unit is not None:
        out["model_unit"] = unit
    return out


@_claim("4.1-initial-stick")
def _c_initial_stick(res: dict[str, Any]) -> Verdict:
    t2 = res["table2"]
    t = t2["first_slip_s"]
    starts_stuck = t is not None and t > 0
    ok = starts_stuck and _within(t, 2.0)
    return _v(t, ok, f"rule: bit stuck at start and first slip within +-20 % of 2 s; the bit winds up and first slips "
                     f"at {t:.2f} s ({_pct(t, 2.0)})" if t is not None else "the bit never slips")


@_claim("4.1-repeated-sticks")
def _c_repeated(res: dict[str, Any]) -> Verdict:
    t2 = res["table2"]
    n = t2["stick_onsets"]
    f = t2["frequency_hz"]
    ok = t2["stick_slip"] and t2["onsets_last"] >= 2
    span = 7 / f if f else math.inf
    return _v(n, ok, f"rule (qualitative; Fig. 5's window is not stated, so the count 7 is not compared): repeated "
                     f"sticks after the transient; {n} stick onsets after it, {_hz(f)} (7 sticks span {span:.0f} s), "
                     f"stuck {100 * t2['stuck_fraction']:.0f} % of the time", unit="stick onsets after transient")


@_claim("4.1-bounded-limit-cycle")
def _c_limit_cycle(res: dict[str, Any]) -> Verdict:
    t2 = res["table2"]
    lo_m, hi_m, lo_l, hi_l = (t2[k] for k in ("twist_mid_min_rad", "twist_mid_max_rad", "twist_last_min_rad", "twist_last_max_rad"))
    span = max(hi_m - lo_m, 1e-12)
    drift = max(abs(hi_l - hi_m), abs(lo_l - lo_m)) / span
    touches = t2["min_bit_speed_last_rad_s"] <= 0.01 * res["conditions"]["table2"]["table_speed_rad_s"]
    cv = t2["period_cv"]
    ok = drift <= 0.05 and touches and cv is not None and cv <= 0.05 and t2["onsets_last"] >= 2
    return _v(f"twist {lo_l:.2f}..{hi_l:.2f} rad (last third) vs {lo_m:.2f}..{hi_m:.2f} rad (middle third)", ok,
              f"rule: twist range of the last third within 5 % of the middle third, bit speed touches 0, period CV <= 5 %; "
              f"drift {100 * drift:.1f} %, min bit speed {t2['min_bit_speed_last_rad_s']:.3f} rad/s, "
              f"period {t2['period_mean_s'] or 0:.1f} s, CV {100 * (cv or 0):.1f} %", unit="")


@_claim("4.2-bounce-max")
def _c_bounce_max(res: dict[str, Any]) -> Verdict:
    t3 = res["table3"]
    x = t3["max_negative_displacement_m"]
    ok = t3["bounce"] and _within(x, -0.007)
    return _v(x, ok, f"rule: x <= -1 mm and min x within +-20 % of -7 mm; bounce {'yes' if t3['bounce'] else 'no'}, "
                     f"min x {_mm(x)} ({_pct(x, -0.007)}) at t = {t3['time_of_max_negative_displacement_s']:.2f} s (paper 29.73 s)")


@_claim("5.1.1-stick-slip-all-lengths")
def _c_ss_lengths(res: dict[str, Any]) -> Verdict:
    rows = _rows(res, "frequency_vs_length", "length_m", _LENGTHS6)
    ratios = [r["peak_bit_speed_ratio"] for r in rows]
    ok = all(r["stick_slip"] for r in rows) and min(ratios) >= 2.0
    return _v(min(ratios), ok, f"rule: stick-slip at every length and peak bit speed >= 2x table speed; stick-slip at "
                               f"{sum(r['stick_slip'] for r in rows)}/6 lengths, peak ratio {min(ratios):.2f}..{max(ratios):.2f}")


@_claim("5.1.1-frequency-6000m")
def _c_f6000(res: dict[str, Any]) -> Verdict:
    f = _row(res, "frequency_vs_length", "length_m", 6000.0)["frequency_hz"]
    return _v(f, _within(f, 0.078), f"rule: within +-20 % of 0.078 Hz; model {_hz(f)} ({_pct(f, 0.078)})")


@_claim("5.1.1-frequency-falls-with-length")
def _c_f_length(res: dict[str, Any]) -> Verdict:
    f = [r["frequency_hz"] for r in _rows(res, "frequency_vs_length", "length_m", _LENGTHS6)]
    drops = -np.diff(f)
    falls = bool(np.all(drops > 0))
    convex = bool(np.all(np.diff(drops) < 0))
    return _v(" > ".join(f"{x:.3f}" for x in f), falls and convex,
              f"rule: strictly falling and each 1000 m drop smaller than the previous (convex); falling {falls}, "
              f"convex {convex} (drops {', '.join(f'{d:.3f}' for d in drops)} Hz)", unit="Hz at 1000..6000 m")


@_claim("5.1.2-stick-slip-all-speeds")
def _c_ss_speeds(res: dict[str, Any]) -> Verdict:
    rows = _rows(res, "frequency_vs_speed", "table_speed_rad_s", _SPEEDS6)
    n = sum(r["stick_slip"] for r in rows)
    missing = [r["table_speed_label"] for r in rows if not r["stick_slip"]]
    return _v(n, n == 6, f"rule: stick-slip (>= 2 stick onsets after the transient) at all 6 speeds; at {n}/6"
                         + (f", none at {', '.join(missing)}" if missing else ""), unit="speeds with stick-slip (of 6)")


def _frequency_trend(res: dict[str, Any], study: str, key: str, values: Sequence[Any], xs: Sequence[float],
                     label: Callable[[dict[str, Any]], str]) -> tuple[float, list[dict[str, Any]], list[str]]:
    rows = _rows(res, study, key, values)
    keep = [(x, r) for x, r in zip(xs, rows) if r["stick_slip"]]
    rho = _rho([x for x, _ in keep], [r["frequency_hz"] for _, r in keep]) if len(keep) >= 3 else math.nan
    return rho, [r for _, r in keep], [label(r) for r in rows if not r["stick_slip"]]


@_claim("5.1.2-frequency-falls-with-speed")
def _c_f_speed(res: dict[str, Any]) -> Verdict:
    rho, keep, none = _frequency_trend(res, "frequency_vs_speed", "table_speed_rad_s", _SPEEDS6, _SPEEDS6,
                                       lambda r: r["table_speed_label"])
    ok = math.isfinite(rho) and rho <= -RANK_TOL
    fs = ", ".join(f"{r['table_speed_label']}: {r['frequency_hz']:.4f}" for r in keep)
    return _v(rho, ok, f"rule: Spearman rho(frequency, speed) <= -{RANK_TOL} over speeds with stick-slip; rho = {rho:+.2f} "
                       f"({fs} Hz)" + (f"; no stick-slip at {', '.join(none)} (suppressed, not a lower frequency)" if none else ""),
              unit="Spearman rho")


@_claim("5.2.1-no-bounce-1000m")
def _c_nb1000(res: dict[str, Any]) -> Verdict:
    r = _row(res, "bounce_vs_length", "length_m", 1000.0)
    x = r["max_negative_displacement_m"]
    ok = not r["bounce"] and _within(x, -0.000655)
    return _v(x, ok, f"rule: no bounce (min x > -1 mm) and min x within +-20 % of -0.655 mm; no bounce {not r['bounce']}, "
                     f"min x {_mm(x)} ({_pct(x, -0.000655)}) at t = {r['time_of_max_negative_displacement_s']:.2f} s")


@_claim("5.2.1-no-obvious-bounce-2000m")
def _c_nb2000(res: dict[str, Any]) -> Verdict:
    r1, r2 = _rows(res, "bounce_vs_length", "length_m", (1000.0, 2000.0))
    x1, x2 = r1["max_negative_displacement_m"], r2["max_negative_displacement_m"]
    ok = not r2["bounce"] and x2 < x1
    return _v(x2, ok, f"rule: min x > -1 mm (no bounce) and below the 1000 m value; min x {_mm(x2)} vs {_mm(x1)} at 1000 m, "
                      f"bounce area {r2['bounce_area_m_s']:.4f} m s" + (" (bounces by the paper's own -1 mm criterion)" if r2["bounce"] else ""))


@_claim("5.2.1-bounce-3000m")
def _c_b3000(res: dict[str, Any]) -> Verdict:
    r = _row(res, "bounce_vs_length", "length_m", 3000.0)
    x = r["max_negative_displacement_m"]
    ok = r["bounce"] and _within(x, -0.0025)
    return _v(x, ok, f"rule: bounce and min x within +-20 % of -2.5 mm; min x {_mm(x)} ({_pct(x, -0.0025)})")


@_claim("5.2.1-bounce-grows-with-length")
def _c_b_length(res: dict[str, Any]) -> Verdict:
    rows = _rows(res, "bounce_vs_length", "length_m", _LENGTHS6)
    x = [r["max_negative_displacement_m"] for r in rows]
    area = [r["bounce_area_m_s"] for r in rows]
    rate = [r["bounce_events"] for r in rows]
    deeper = bool(np.all(np.diff(x) < 0))
    b45 = rows[3]["bounce"] and rows[4]["bounce"]
    most = rows[5]["bounce_time_fraction"] > 0.5
    ra, rr = _rho(_LENGTHS6, area), _rho(_LENGTHS6, rate)
    ok = deeper and b45 and most and ra >= RANK_TOL and rr >= RANK_TOL
    return _v(x[-1], ok, f"rule: min x strictly deeper with length, bounce at 4000/5000 m, x <= -1 mm > 50 % of the 6000 m run, "
                         f"Spearman(area, length) and (bounce events, length) >= {RANK_TOL}; deeper {deeper}, 4000/5000 m {b45}, "
                         f"6000 m below threshold {100 * rows[5]['bounce_time_fraction']:.0f} % of the run, rho(area) {ra:+.2f} "
                         f"(areas {', '.join(f'{a:.4f}' for a in area)} m s), rho(events) {rr:+.2f}", unit="m (min x at 6000 m)")


def _speed_rows(res: dict[str, Any]) -> list[dict[str, Any]]:
    return _rows(res, "bounce_vs_speed", "table_speed_rad_s", _SPEEDS6)


@_claim("5.2.2-bounce-2pi3")
def _c_b2pi3(res: dict[str, Any]) -> Verdict:
    r = _row(res, "bounce_vs_speed", "table_speed_rad_s", 2 * PI / 3)
    amp = -r["max_negative_displacement_m"]
    ok = _within(amp, 0.0105) and r["bounce_time_fraction"] > 0.5
    return _v(amp, ok, f"rule: amplitude |min x| within +-20 % of 10.5 mm and x <= -1 mm > 50 % of the run; |min x| {_mm(amp)} "
                       f"({_pct(amp, 0.0105)}), below threshold {100 * r['bounce_time_fraction']:.0f} % of the run")


@_claim("5.2.2-bounce-pi-slightly-lower")
def _c_bpi(res: dict[str, Any]) -> Verdict:
    r23, r1 = _rows(res, "bounce_vs_speed", "table_speed_rad_s", (2 * PI / 3, PI))
    a23, a1 = -r23["max_negative_displacement_m"], -r1["max_negative_displacement_m"]
    drop = 1 - a1 / a23 if a23 > 0 else math.nan
    ok = 0 < drop <= REL_TOL
    return _v(drop, ok, f"rule: |min x| at pi lower than at 2pi/3 by 0-20 % ('slightly'); {_mm(a1)} vs {_mm(a23)}, "
                        f"change {-100 * drop:+.0f} %", unit="fractional amplitude drop 2pi/3 -> pi")


@_claim("5.2.2-min-amplitude-5pi3")
def _c_bmin(res: dict[str, Any]) -> Verdict:
    rows = _speed_rows(res)
    amps = [-r["max_negative_displacement_m"] for r in rows]
    i = int(np.argmin(amps))
    a53 = amps[3]
    ok = i == 3 and _within(a53, 0.00545)
    return _v(a53, ok, f"rule: smallest |min x| of the sweep at 5pi/3 and within +-20 % of 5.45 mm; smallest at "
                       f"{rows[i]['table_speed_label']} ({_mm(amps[i])}), at 5pi/3 {_mm(a53)} ({_pct(a53, 0.00545)})")


@_claim("5.2.2-max-4pi3")
def _c_bmax(res: dict[str, Any]) -> Verdict:
    rows = _speed_rows(res)
    amps = [-r["max_negative_displacement_m"] for r in rows]
    areas = [r["bounce_area_m_s"] for r in rows]
    i = int(np.argmax(amps))
    a43 = areas[2]
    ok = i == 2 and _within(a43, 0.0731) and _within(amps[2], 0.0161)
    return _v(a43, ok, f"rule: largest |min x| at 4pi/3, within +-20 % of 16.1 mm, area within +-20 % of 0.0731 m s; largest "
                       f"at {rows[i]['table_speed_label']} ({_mm(amps[i])}); at 4pi/3 {_mm(amps[2])}, area {a43:.4f} m s "
                       f"({_pct(a43, 0.0731)}); largest area {max(areas):.4f} m s at {rows[int(np.argmax(areas))]['table_speed_label']}")


@_claim("5.2.2-area-drop-5pi3")
def _c_bdrop(res: dict[str, Any]) -> Verdict:
    r43, r53, r2 = _rows(res, "bounce_vs_speed", "table_speed_rad_s", (4 * PI / 3, 5 * PI / 3, 2 * PI))
    da = 1 - r53["bounce_area_m_s"] / r43["bounce_area_m_s"] if r43["bounce_area_m_s"] > 0 else math.nan
    dx = 1 - r53["max_negative_displacement_m"] / r2["max_negative_displacement_m"]
    ok = _within(da, 0.93) and _within(dx, 0.66)
    return _v(da, ok, f"rule: area drop 4pi/3 -> 5pi/3 within +-20 % of 93 % and |min x| drop 2pi -> 5pi/3 within +-20 % of 66 %; "
                      f"area {r43['bounce_area_m_s']:.4f} -> {r53['bounce_area_m_s']:.4f} m s (drop {100 * da:.0f} %, negative = rise), "
                      f"|min x| drop {100 * dx:.0f} %")


@_claim("5.2.2-higher-speed-less-bounce")
def _c_bspeed(res: dict[str, Any]) -> Verdict:
    rows = _speed_rows(res)
    areas = [r["bounce_area_m_s"] for r in rows]
    rho = _rho(_SPEEDS6, areas)
    return _v(rho, rho <= -RANK_TOL, f"rule: Spearman rho(bounce area, speed) <= -{RANK_TOL}; rho = {rho:+.2f} "
                                     f"(areas {', '.join(f'{a:.4f}' for a in areas)} m s, 2pi/3..7pi/3)", unit="Spearman rho")


@_claim("6.1-frequency-falls-with-pipe-size")
def _c_fpipe(res: dict[str, Any]) -> Verdict:
    idx = list(range(len(PIPE_NAMES)))
    rho, keep, none = _frequency_trend(res, "frequency_vs_pipe", "pipe", PIPE_NAMES, idx, lambda r: r["pipe"])
    ok = math.isfinite(rho) and rho <= -RANK_TOL
    fs = ", ".join(f"{r['pipe']}: {r['frequency_hz']:.4f}" for r in keep)
    return _v(rho, ok, f"rule: Spearman rho(frequency, Table 8 order) <= -{RANK_TOL} over pipes with stick-slip; rho = {rho:+.2f} "
                       f"({fs} Hz)" + (f"; no stick-slip with {', '.join(none)}" if none else ""), unit="Spearman rho")


@_claim("6.1-upset-higher-frequency")
def _c_upset(res: dict[str, Any]) -> Verdict:
    parts, n_cmp, n_ok = [], 0, 0
    for a, b in _PIPE_PAIRS:
        fa, fb = _row(res, "frequency_vs_pipe", "pipe", a)["frequency_hz"], _row(res, "frequency_vs_pipe", "pipe", b)["frequency_hz"]
        if fa and fb:
            n_cmp += 1
            n_ok += fb > fa
            parts.append(f"{b} {fb:.4f} {'>' if fb > fa else '<='} {a} {fa:.4f}")
        else:
            parts.append(f"{a[:-2]}: {'no stick-slip' if not (fa or fb) else 'stick-slip with one only'}")
    ok = n_cmp >= 3 and n_ok == n_cmp
    return _v(n_ok, ok, f"rule: 'b' > 'a' in every size where both stick-slip, >= 3 sizes compared; {n_ok}/{n_cmp}: "
                        + "; ".join(parts), unit="sizes with b > a")


@_claim("6.1-5b-vs-6-5/8b")
def _c_5b(res: dict[str, Any]) -> Verdict:
    f5 = _row(res, "frequency_vs_pipe", "pipe", "5 b")["frequency_hz"]
    f6 = _row(res, "frequency_vs_pipe", "pipe", "6 5/8 b")["frequency_hz"]
    inc = f5 / f6 - 1 if f6 else None
    why = f"{_hz(f5)} vs {_hz(f6)}" + (f", +{100 * inc:.0f} %" if inc is not None else ": 6 5/8 b has no stick-slip, ratio undefined")
    return _v(inc, _within(inc, 0.35), f"rule: f(5 b)/f(6 5/8 b) - 1 within +-20 % of 0.35; {why}")


@_claim("6.1-wob-frequency")
def _c_fwob(res: dict[str, Any]) -> Verdict:
    r10, r70 = _rows(res, "frequency_vs_wob", "wob_n", (1e4, 7e4))
    f10, f70 = r10["frequency_hz"], r70["frequency_hz"]
    inc = f70 / f10 - 1 if f10 else None
    ss = [r for r in res["frequency_vs_wob"] if r["stick_slip"]]
    rho = _rho([r["wob_n"] for r in ss], [r["frequency_hz"] for r in ss]) if len(ss) >= 3 else math.nan
    why = (f"f(70 kN) {_hz(f70)}, f(10 kN) {_hz(f10)}" + (f" ({100 * inc:+.0f} %)" if inc is not None else
                                                          " (no stick-slip at 10 kN: ratio undefined)"))
    return _v(inc, _within(inc, 0.125), f"rule: f(70 kN)/f(10 kN) - 1 within +-20 % of 0.125 (the paper contradicts itself: "
                                        f"its text also says the frequency declines with WOB); {why}; over WOBs with stick-slip "
                                        f"rho(frequency, WOB) = {rho:+.2f}")


@_claim("6.1-higher-wob-suppresses-stick-slip")
def _c_wob_ss(res: dict[str, Any]) -> Verdict:
    rows = _rows(res, "frequency_vs_wob", "wob_n", _WOBS7)
    ssi = [r["ssi"] if r["ssi"] is not None else math.inf for r in rows]
    rho = _rho(_WOBS7, ssi)
    stuck = ", ".join(f"{r['wob_n'] / 1e3:.0f} kN: {100 * r['stuck_fraction']:.0f} %" for r in rows)
    return _v(rho, rho <= -RANK_TOL, f"rule: Spearman rho(SSI, WOB) <= -{RANK_TOL}; rho = {rho:+.2f}, SSI "
                                     f"{ssi[0]:.2f} -> {ssi[-1]:.2f}, stuck {stuck} (stick-slip worsens with WOB, as in RGD)",
              unit="Spearman rho(SSI, WOB)")


def _pipe_areas(res: dict[str, Any]) -> dict[str, float]:
    return {p: _row(res, "bounce_vs_pipe", "pipe", p)["bounce_area_m_s"] for p in PIPE_NAMES}


@_claim("6.2-middle-pipes-less-bounce")
def _c_middle(res: dict[str, Any]) -> Verdict:
    a = _pipe_areas(res)
    small = (a["4 1/2 a"] + a["4 1/2 b"]) / 2
    large = (a["6 5/8 a"] + a["6 5/8 b"]) / 2
    mid = sum(a[p] for p in PIPE_NAMES[2:6]) / 4
    ok = mid <= (1 - REL_TOL) * small and mid <= (1 - REL_TOL) * large
    return _v(mid, ok, f"rule (Fig. 15(f) conditions): mean area of the 4 middle pipes >= 20 % below the mean of the 2 smallest "
                       f"and of the 2 largest; middle {mid:.5f}, smallest {small:.5f}, largest {large:.5f} m s",
              unit="m s (mean area, middle pipes)")


@_claim("6.2-ordinary-less-bounce")
def _c_ordinary(res: dict[str, Any]) -> Verdict:
    a = _pipe_areas(res)
    much = sum(a[pa] <= (1 - REL_TOL) * a[pb] for pa, pb in _PIPE_PAIRS)
    lower = sum(a[pa] < a[pb] for pa, pb in _PIPE_PAIRS)
    return _v(much, much >= 3, f"rule (Fig. 15(f) conditions): area(a) <= 0.8 area(b) ('much lower') in >= 3 of 4 sizes; "
                               f"much lower in {much}/4, lower at all in {lower}/4 ("
                               + ", ".join(f"{pa[:-2]}: {a[pa]:.5f} (a) vs {a[pb]:.5f} (b)" for pa, pb in _PIPE_PAIRS) + " m s)",
              unit="sizes with area(a) <= 0.8 area(b)")


@_claim("6.2-wob-bounce-area")
def _c_wob_area(res: dict[str, Any]) -> Verdict:
    rows = _rows(res, "bounce_vs_wob", "wob_n", _WOBS7)
    hi = float(np.mean([r["bounce_area_m_s"] for r in rows[4:]]))
    lo = float(np.mean([r["bounce_area_m_s"] for r in rows[:4]]))
    ratio = lo / hi if hi > 0 else None
    ok = _within(hi, 0.023) and _within(ratio, 6.5)
    rho = _rho(_WOBS7, [r["bounce_area_m_s"] for r in rows])
    return _v(hi, ok, f"rule (Fig. 15(f) conditions): mean area 50-70 kN within +-20 % of 0.023 m s and the 10-40 kN mean "
                      f"6.5x it (+-20 %); means {hi:.5f} (50-70 kN) and {lo:.5f} m s (10-40 kN)"
                      + (f", ratio {ratio:.1f}" if ratio is not None else ", ratio undefined")
                      + f"; trend rho(area, WOB) = {rho:+.2f}")


@_claim("7-speed-and-wob-suppress-both")
def _c_conclusion(res: dict[str, Any]) -> Verdict:
    sp = _rows(res, "frequency_vs_speed", "table_speed_rad_s", _SPEEDS6)
    wb = _rows(res, "frequency_vs_wob", "wob_n", _WOBS7)
    bs = _speed_rows(res)
    bw = _rows(res, "bounce_vs_wob", "wob_n", _WOBS7)

    def ssi(r: dict[str, Any]) -> float:
        return r["ssi"] if r["ssi"] is not None else math.inf

    def ff(rows: list[dict[str, Any]], xs: Sequence[float]) -> float:
        k = [(x, r["frequency_hz"]) for x, r in zip(xs, rows) if r["stick_slip"]]
        return _rho([a for a, _ in k], [b for _, b in k]) if len(k) >= 3 else math.nan

    parts = {
        "stick-slip frequency vs speed": ff(sp, _SPEEDS6),
        "stick-slip SSI vs speed": _rho(_SPEEDS6, [ssi(r) for r in sp]),
        "stick-slip frequency vs WOB": ff(wb, _WOBS7),
        "stick-slip SSI vs WOB": _rho(_WOBS7, [ssi(r) for r in wb]),
        "bounce area vs speed": _rho(_SPEEDS6, [r["bounce_area_m_s"] for r in bs]),
        "bounce area vs WOB": _rho(_WOBS7, [r["bounce_area_m_s"] for r in bw]),
    }
    ok_parts = {k: math.isfinite(v) and v <= -RANK_TOL for k, v in parts.items()}
    n_ok = sum(ok_parts.values())
    return _v(n_ok, n_ok == len(parts), f"rule: every one of 6 trends has Spearman rho <= -{RANK_TOL} (frequency over rows "
                                        f"with stick-slip; Tables 5/7 and the WOB sweeps); "
                                        + "; ".join(f"{k} {v:+.2f}" + (" ok" if ok_parts[k] else " FAIL") for k, v in parts.items()),
              unit=f"trends that fall (of {len(parts)})")


def evaluate_claims(results: dict[str, Any], claims: list[dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """One verdict per claim (every id of ``claims``, default the packaged claims.json).

    Each entry: ``id``, ``section``, ``claim`` (the paper's statement), ``paper_value``,
    ``unit`` (of the paper value), ``model_value`` (a number where the claim has one, else a
    short string or count), ``model_unit`` where it differs, ``reproduced`` (bool) and
    ``reason`` (the rule and the numbers it was applied to). A claim whose conditions were
    not run (``--quick``) or that has no rule gets ``reproduced = False`` and says why.
    """
    claims = load_claims() if claims is None else claims
    out: list[dict[str, Any]] = []
    for c in claims:
        entry: dict[str, Any] = {
            "id": c["id"],
            "section": c["section"],
            "claim": c["claim"],
            "paper_value": c.get("value"),
            "unit": c.get("unit", ""),
        }
        fn = _EVALUATORS.get(c["id"])
        if fn is None:
            entry.update(model_value=None, reproduced=False, reason="no rule implemented for this claim id")
        else:
            try:
                entry.update(fn(results))
            except _NotRun as e:
                entry.update(model_value=None, reproduced=False,
                             reason=f"not evaluated: a condition it needs was not run ({e}); use the full mode")
        if "conditions_note" in c:
            entry["conditions_note"] = c["conditions_note"]
        out.append(entry)
    return out


def claim_counts(claims: list[dict[str, Any]]) -> dict[str, int]:
    """Headline counts: ``total``, ``reproduced``, ``not_reproduced``."""
    n = sum(bool(c["reproduced"]) for c in claims)
    return {"total": len(claims), "reproduced": n, "not_reproduced": len(claims) - n}


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------


def _fmt(v: Any, nd: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if v == 0:
            return "0"
        if abs(v) >= 1e4 or abs(v) < 1e-3:
            return f"{v:.3e}"
        return f"{v:.{nd}g}"
    return str(v).replace("|", "/")


def _table(headers: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(_fmt(x) for x in r) + " |" for r in rows]
    return "\n".join(lines)


STUDY_TITLES = {
    "frequency_vs_length": ("Stick-slip frequency vs pipe length (Table 4, Figs. 9-10)", "length_m", "l_d (m)"),
    "frequency_vs_speed": ("Stick-slip frequency vs table speed (Table 5, Figs. 11-12)", "table_speed_label", "table speed (rad/s)"),
    "frequency_vs_pipe": ("Stick-slip frequency vs Table 8 pipe (Section 6.1, Fig. 17)", "pipe", "pipe"),
    "frequency_vs_wob": ("Stick-slip frequency vs WOB (Section 6.1, Fig. 18)", "wob_n", "WOB"),
    "bounce_vs_length": ("Bit bounce vs pipe length (Table 6, Figs. 13-14)", "length_m", "l_d (m)"),
    "bounce_vs_speed": ("Bit bounce vs table speed (Table 7, Figs. 15-16)", "table_speed_label", "table speed (rad/s)"),
    "bounce_vs_pipe": ("Bit bounce vs Table 8 pipe (Section 6.2, Fig. 19; Fig. 15(f) conditions)", "pipe", "pipe"),
    "bounce_vs_wob": ("Bit bounce vs WOB (Section 6.2, Fig. 20; Fig. 15(f) conditions)", "wob_n", "WOB"),
}

_ROW_COLS = (
    ("frequency_hz", "f onsets (Hz)"),
    ("spectral_frequency_hz", "f spectral (Hz)"),
    ("ssi", "SSI"),
    ("stuck_fraction", "stuck frac."),
    ("peak_bit_speed_ratio", "peak/table speed"),
    ("max_negative_displacement_m", "min x (m)"),
    ("bounce_area_m_s", "bounce area (m s)"),
    ("bounce_time_fraction", "time x<=-1mm"),
    ("late_bounce_area_m_s", "area, 2nd half (m s)"),
    ("rop_m_h", "ROP (m/h)"),
)


def _cond_line(c: dict[str, Any]) -> str:
    parts = []
    for k in ("source", "wob_n", "length_m", "table_speed_rad_s", "pipe", "duration_s", "start"):
        if k in c:
            v = c[k]
            if isinstance(v, list):
                v = f"{len(v)} values" if k != "pipe" else "all Table 8"
            elif k == "table_speed_rad_s":
                v = f"{speed_label(v)} ({v:.4f})"
            parts.append(f"{k} = {v}")
    return "; ".join(parts)


def sweep_findings(results: dict[str, Any]) -> list[str]:
    """One plain sentence per sweep: the Spearman trends of its key metrics (computed, not written by hand)."""
    lines: list[str] = []
    for key in STUDY_KEYS:
        rows = results.get(key, [])
        if len(rows) < 3:
            continue
        vkey = {"length": "length_m", "speed": "table_speed_rad_s", "pipe": "pipe", "wob": "wob_n"}[key.split("_vs_")[1]]
        xs = [float(i) if isinstance(r[vkey], str) else float(r[vkey]) for i, r in enumerate(rows)]
        what = key.split("_vs_")[1] + (" (Table 8 order)" if vkey == "pipe" else "")
        if key.startswith("frequency"):
            keep = [(x, r["frequency_hz"]) for x, r in zip(xs, rows) if r["stick_slip"]]
            none = [str(r["table_speed_label"]) if "table_speed_label" in r else
                    (f"{r[vkey] / 1e3:g} kN" if vkey == "wob_n" else str(r[vkey])) for r in rows if not r["stick_slip"]]
            rf = _rho([a for a, _ in keep], [b for _, b in keep]) if len(keep) >= 3 else math.nan
            rs = _rho(xs, [r["ssi"] if r["ssi"] is not None else math.inf for r in rows])
            lines.append(f"`{key}`: stick-slip in {len(keep)}/{len(rows)} runs; frequency vs {what} rho = {rf:+.2f} "
                         f"over those; severity SSI vs {what} rho = {rs:+.2f}"
                         + (f"; no stick-slip at {', '.join(none)}." if none else "."))
        else:
            ra = _rho(xs, [r["bounce_area_m_s"] for r in rows])
            rx = _rho(xs, [-r["max_negative_displacement_m"] for r in rows])
            nb = sum(bool(r["bounce"]) for r in rows)
            lines.append(f"`{key}`: bounce (min x <= -1 mm) in {nb}/{len(rows)} runs; bounce area vs {what} rho = {ra:+.2f}; "
                         f"depth of the largest negative displacement vs {what} rho = {rx:+.2f}.")
    return lines


def render_report(
    results: dict[str, Any],
    claims: list[dict[str, Any]],
    figures: dict[str, str] | None = None,
    runtime_s: float | None = None,
) -> str:
    """The Markdown report. ``figures`` maps figure keys to paths relative to the report."""
    figs = figures or {}
    counts = claim_counts(claims)
    cond = results["conditions"]
    P = results["parameters"]

    def fig(key: str, alt: str) -> str:
        return f"\n![{alt}]({figs[key]})\n" if key in figs else ""

    out: list[str] = []
    out.append("# Paper reproduction: stick-slip and bit bounce (J. Vibroengineering 2642)\n")
    if results.get("mode") == "quick":
        out.append("> **QUICK MODE** (`--quick`): short runs and reduced sweeps for tests/CI. These numbers are "
                   "**not** the report's; run `python evaluate.py --paper --out DIR` for the real one.\n")
    out.append(f"**Headline: {counts['reproduced']} of {counts['total']} claims reproduced, "
               f"{counts['not_reproduced']} not reproduced** (rules below; every verdict is computed from the model's "
               "numbers, none is set by hand)." + (f" Runtime {runtime_s:.1f} s." if runtime_s is not None else "") + "\n")
    out.append("The model, equation by equation, with every deviation from the paper, is in `docs/model.md`. "
               "This report uses the project's defaults (`drill_env.ModelParams.paper(length_m, pipe)`) unchanged: "
               "no parameter was tuned per study. Three parameters the paper does not give were calibrated once, "
               "for the whole model, against some of these very studies (docs/model.md Section 8): "
               "`static_torque_factor` (1.8) against stick-slip at 1000-6000 m and 0.078 Hz at 6000 m (Table 4), "
               "`rock_damping_n_s_m` (2e6 N s/m) and `effective_collar_length_m` (9.144 m) against no bounce at "
               "1000 m and bounce growing from 3000 m (Table 6, Fig. 13) and the bounce peak near 4 pi/3 (Fig. 16). "
               "Verdicts on those claims (5.1.1-*, 5.2.1-*) show that the calibration holds, not an independent "
               "confirmation of the paper. Machine-readable results: `results.json` "
               "(non-finite metrics, e.g. an infinite MSE, are written as `null`).\n")

    out.append("## Verdict rules\n")
    out.append(f"- A paper number is reproduced if the model's number is within +-{100 * REL_TOL:.0f} % of it.\n"
               "- A claim with several parts (a number and a statement) needs every part.\n"
               f"- A trend (\"falls with\", \"grows with\") needs a Spearman rank correlation of the right sign with "
               f"|rho| >= {RANK_TOL} over the sweep, or strict monotonicity where the claim says so (frequency vs length).\n"
               "- Stick-slip is present when the bit sticks at least twice after the transient (frequency > 0). "
               "Frequency trends use only rows with stick-slip; rows without are named in the reason.\n"
               "- Bit bounce: x <= -s0 = -1 mm at some time of the whole run. Bounce area: integral of max(0, -s0 - x) dt, m s.\n"
               "- Claims that need a condition the run did not cover (`--quick`) count as not reproduced, with that reason.\n")

    out.append("## Study conditions and durations\n")
    out.append(f"Fixed step dt = {cond['table2']['dt_s']:g} s, output every {cond['table2']['sample_dt_s']:g} s, "
               f"every run starts from rest (bit stuck on the rock under the static WOB, untwisted string, table at speed). "
               f"Stick-slip runs: {cond['frequency_vs_length']['duration_s']:g} s, stick-slip metrics skip the first "
               f"{cond['frequency_vs_length']['stick_slip_transient_s']:g} s. Table 2 (phase portrait) run: "
               f"{cond['table2']['duration_s']:g} s. Bounce runs: {cond['bounce_vs_length']['duration_s']:g} s, bounce "
               "metrics over the whole run (as the paper reads its largest displacements off whole runs). "
               "Section 6.2 contradicts itself (it cites Table 4's 40 kN, pi rad/s and takes Fig. 15(f), 10 kN, "
               "1000 m, 7pi/3, as its example): this report uses the **Fig. 15(f) conditions** (1000 m, 7pi/3; 10 kN for the "
               "pipe sweep), as claims.json does.\n")
    out.append(_table(("study", "conditions"), [(k, _cond_line(v)) for k, v in cond.items()]) + "\n")

    out.append("## Parameters\n")
    out.append("Paper Table 1 values are the defaults; the quantities the paper leaves out are named fields "
               "(sources and calibration in `docs/model.md`). Key defaults:\n")
    rb, st = P["rock_bit"], P["string"]
    out.append(_table(("RockBitParams field", "default"), rb.items()) + "\n")
    out.append(_table(("StringParams field", "default"), st.items()) + "\n")
    out.append(_table(("MudParams field", "default"), P["mud"].items()) + "\n")
    out.append(f"Top drive: mode `{P['top_drive']['mode']}` (the paper's rotary table, an ideal speed source).\n")
    dcols = ("axial_mass_kg", "axial_stiffness_n_m", "torsional_stiffness_n_m_rad", "torsional_inertia_kg_m2",
             "torsional_damping_n_m_s_rad", "torsional_frequency_hz", "axial_frequency_rad_s")
    out.append("Derived quantities (`ModelParams.paper(L).derived()`, pipe 5 b):\n")
    out.append(_table(("l_d (m)", *dcols), [(d["length_m"], *(d[c] for c in dcols)) for d in P["derived_vs_length"]]) + "\n")
    out.append("Derived quantities per Table 8 pipe at 6000 m:\n")
    pcols = ("pipe_area_m2", "pipe_polar_moment_m4", "axial_stiffness_n_m", "torsional_stiffness_n_m_rad",
             "torsional_inertia_kg_m2", "torsional_frequency_hz")
    out.append(_table(("pipe", *pcols), [(d["pipe"], *(d[c] for c in pcols)) for d in P["derived_vs_pipe"]]) + "\n")
    common = ", ".join(f"{k} = {_fmt(P['derived_vs_length'][0][k])}" for k in
                       ("collar_mass_kg", "added_fluid_mass_kg", "cutting_stiffness_n_m", "series_ratio_kappa"))
    out.append(f"Independent of length: {common}.\n")

    out.append("## Table 2 case: stick-slip (40 kN, 4000 m, pi/3 rad/s; Figs. 4-7)\n")
    t2 = results["table2"]
    out.append(_table(("metric", "value"), [(k, v) for k, v in t2.items()]) + "\n")
    out.append(fig("table2", "Table 2 case: bit speed, bit angle, torsional phase plane, axial displacement"))
    out.append("## Table 3 case: bit bounce (10 kN, 4000 m, 1.5 pi rad/s; Fig. 8)\n")
    t3 = results["table3"]
    out.append(_table(("metric", "value"), [(k, v) for k, v in t3.items()]) + "\n")
    out.append(fig("table3", "Table 3 case"))

    out.append("## What the model gives (trends over each sweep)\n")
    out.extend(f"- {line}" for line in sweep_findings(results))
    out.append("")
    out.append("## Sweeps\n")
    for key in STUDY_KEYS:
        title, vkey, vlabel = STUDY_TITLES[key]
        out.append(f"### {title}\n")
        out.append(f"Conditions: {_cond_line(cond[key])}.\n")
        vfmt = (lambda v: f"{v / 1e3:g} kN") if vkey == "wob_n" else (lambda v: v)
        out.append(_table((vlabel, *(h for _, h in _ROW_COLS)),
                          [(vfmt(r[vkey]), *(r[k] for k, _ in _ROW_COLS)) for r in results[key]]) + "\n")
        out.append(fig(key, title))
        if key == "bounce_vs_length":
            out.append(fig("bounce_vs_length_traces", "Axial displacement vs time per length (cf. Fig. 13)"))
        if key == "bounce_vs_speed":
            out.append(fig("bounce_vs_speed_traces", "Axial displacement vs time per table speed (cf. Fig. 15)"))
        if key == "frequency_vs_length":
            out.append(fig("frequency_vs_length_traces", "Bit speed vs time per length (cf. Fig. 9)"))

    out.append("## Claims\n")
    out.append(f"{counts['reproduced']} of {counts['total']} reproduced.\n")
    out.append(_table(("id", "section", "paper statement", "paper value", "model value", "reproduced", "reason"),
                      [(c["id"], c["section"], c["claim"],
                        "-" if c["paper_value"] is None else f"{_fmt(c['paper_value'])} {c['unit']}",
                        "-" if c["model_value"] is None else f"{_fmt(c['model_value'])} {c.get('model_unit', c['unit'])}",
                        "**yes**" if c["reproduced"] else "no", c["reason"]) for c in claims]) + "\n")
    out.append("## Notes\n")
    out.append("- The paper's own contradictions are kept as claims and judged as stated: Section 6.1 gives a 12.5 % higher "
               "frequency at 70 kN than at 10 kN and then says the frequency declines with WOB; Section 6.2 names two "
               "different operating points (see above) and says both that bounce is *not severe* at low WOB and that the "
               "low-WOB area is 6.5 times the high-WOB one.\n"
               "- Where the model has no stick-slip at a sweep point (frequency 0), stick-slip is suppressed there; the "
               "frequency claims are about the frequency while stick-slip persists, so such points are left out of "
               "frequency trends and named in the reasons. The SSI (severity) covers every point.\n"
               "- `late_bounce_area_m_s` (bounce area over the second half of a run) separates sustained bounce from "
               "a start-up transient of the start from rest: where it is 0 the bounce died out (e.g. the Table 3 case "
               f"here: {_fmt(results['table3']['late_bounce_area_m_s'])} m s in its second half, while the paper's "
               "Fig. 8 grows to its extreme at 29.73 s).\n"
               + "".join(f"- In `{k}` every bounce is a start-up transient (bounce area > 0 over the whole run but 0 over "
                         "the second half in every run); its verdicts rest on the start from rest.\n"
                         for k in STUDY_KEYS if k.startswith("bounce") and results.get(k)
                         and any(r["bounce_area_m_s"] > 0 for r in results[k])
                         and all(r["late_bounce_area_m_s"] == 0 for r in results[k]))
               + "- The paper's experiment curves (Figs. 10, 12, 14, 16-20) are not reproduced: only the numerical model is.\n")
    return "\n".join(out)


