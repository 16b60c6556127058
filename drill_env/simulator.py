"""Python front end of the compiled integrator: packing, seeding, chunked and batched runs.

* :class:`BatchSimulator` holds the state and history of N independent scenarios and
  advances them in chunks with new setpoints (what the Gymnasium envs call every step).
* :func:`simulate` runs one scenario for a duration and returns a :class:`Trajectory`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from . import kernel as K
from .bitrock import steady_bit
from .params import ModelParams, OperatingPoint, check_range
from .schema import PARAMS, RECORD, P, S

__all__ = [
    "DEFAULT_DT_S",
    "HISTORY_SAMPLES_PER_BLADE",
    "SimulationError",
    "Trajectory",
    "BatchSimulator",
    "simulate",
    "pack_params",
    "steady_state",
]

DEFAULT_DT_S = 2.5e-3
"""Default fixed step, s (the step that passes the convergence tests; docs/model.md Sec. 7)."""

HISTORY_SAMPLES_PER_BLADE = 256
"""History grid: samples of the cut surface per blade pass (2 pi / n rad)."""

PARALLEL_MIN_BATCH = 8
"""Batches at least this large run the ``parallel=True`` kernel on numba's thread pool; smaller
ones (every single env) run :func:`kernel.advance_batch_serial` on the calling thread, which
never starts the pool (measured on 2 busy cores: one scenario of 1000 steps took 0.28 ms on one
thread, 6 ms on two). A process that only ran small batches can therefore fork safely."""


def _prefer_forksafe_threading_layer() -> None:
    """Make numba pick a fork-safe threading layer for the batched kernel, unless the user chose one.

    numba's default on Linux is GNU OpenMP when present, and a process that has started a GNU
    OpenMP pool kills every child it forks (``fork() called from a process already using GNU
    OpenMP``): Gymnasium's ``AsyncVectorEnv`` and tianshou's ``SubprocVectorEnv`` fork by
    default. ``"forksafe"`` selects TBB if installed, else the built-in ``workqueue`` layer,
    which measured the same speed as OpenMP for the 64-scenario vector env (docs/env.md).
    Nothing changes when ``NUMBA_THREADING_LAYER`` is set, when the code already set
    ``numba.config.THREADING_LAYER``, or when the pool has already been started.
    """
    from numba.np.ufunc import parallel

    if "NUMBA_THREADING_LAYER" in os.environ or str(numba.config.THREADING_LAYER).lower() != "default":
        return
    if getattr(parallel, "_is_initialized", False):
        return
    numba.config.THREADING_LAYER = "forksafe"


_prefer_forksafe_threading_layer()


class SimulationError(RuntimeError):
    """The integration blew up (non-finite state or runaway); no NaN is ever returned."""


_ERRORS = {1: "the state became non-finite", 2: "runaway: |bit speed| > 1000 rad/s or |x| > 10 m"}


def check_state(state: np.ndarray, context: Callable[[int], str], hint: str = "") -> None:
    """Raise :class:`SimulationError` for the first scenario ``b`` of a batch state whose error slot
    is set: what went wrong (:data:`_ERRORS`), when, ``context(b)`` in parentheses (the step used),
    then ``hint``."""
    err = state[:, S.ERR].astype(int)
    if np.any(err):
        b = int(np.flatnonzero(err)[0])
        raise SimulationError(f"scenario {b}: {_ERRORS.get(int(err[b]), 'unknown error')} at t = "
                              f"{state[b, S.T]:.4f} s ({context(b)}){hint}")


def history_length() -> int:
    """Ring-buffer length of the delay history: the next power of two above one blade pass
    of samples plus ``kernel.HIST_PAD`` (a power of two makes the ring index a bit mask)."""
    return 1 << (HISTORY_SAMPLES_PER_BLADE + K.HIST_PAD - 1).bit_length()


def _param_values(params: ModelParams) -> dict[str, float]:
    """Kernel parameter values by schema name (``schema.PARAMS``), SI units."""
    r, td = params.rock, params.top_drive
    dq = params.derived()
    return {
        "KR": r.rock_stiffness_n_m,
        "CR": r.rock_damping_n_s_m,
        "S0": r.profile_amplitude_m,
        "NBIT": r.profile_lobes,
        "A": r.bit_radius_m,
        "EPS": r.specific_energy_pa,
        "MU": r.friction_mu,
        "GAMMA": r.bit_gamma,
        "NBL": r.blades,
        "KC": dq.cutting_stiffness_n_m,
        "WFMAX": r.wear_flat_force_max_n,
        "STATIC": r.static_torque_factor,
        "STRIBECK": r.stribeck_ratio,
        "STRIBECK_W": r.stribeck_speed_rad_s,
        "MA": dq.axial_mass_kg,
        "CD": dq.axial_damping_n_s_m,
        "KD": dq.axial_stiffness_n_m,
        "KTOR": dq.torsional_stiffness_n_m_rad,
        "ITOR": dq.torsional_inertia_kg_m2,
        "CTOR": dq.torsional_damping_n_m_s_rad,
        "TDMODE": 0.0 if td.mode == "ideal" else 1.0,
        "TDACC": td.max_acceleration_rad_s2,
        "WOBRATE": td.wob_rate_n_s,
        "TDJ": td.inertia_kg_m2,
        "TDKP": td.kp_n_m_s,
        "TDKI": td.ki_n_m,
        "TDTMAX": td.max_torque_n_m,
        "TDPMAX": td.max_power_w,
        "ADTAU": td.autodriller_time_s,
        "DPHI": 2.0 * math.pi / r.blades / HISTORY_SAMPLES_PER_BLADE,
        "TORQUE_ON": 1.0 if r.bit_torque_enabled else 0.0,
        "CUT_ON": 1.0 if r.rock_contact_enabled else 0.0,
        "UMAX": r.cutter_exposure_m,
        "BODYTAU": r.body_relaxation_s,
        "VWCUT": 1.0 if r.weaken_cutting_torque else 0.0,
        "RATEB": r.rate_exponent,
        "RATEW": r.rate_reference_speed_rad_s,
        "PFIXED": 1.0 if r.profile_model == "fixed" else 0.0,
        "CTREL": dq.string_damping_n_m_s_rad,
        "TWALL": dq.wall_torque_n_m,
        "WALLR": params.string.wall_static_ratio,
        "WALLW": params.string.wall_stribeck_speed_rad_s,
    }


def pack_params(params: ModelParams) -> np.ndarray:
    """Pack a :class:`ModelParams` into the kernel's float64 parameter vector (``schema.P``)."""
    if not isinstance(params, ModelParams):
        raise ValueError(f"params must be a ModelParams, got {type(params).__name__}")
    values = _param_values(params)
    missing = {f.name for f in PARAMS} ^ set(values)
    if missing:  # the schema and this table must name the same slots
        raise RuntimeError(f"kernel parameter slots without a value or unknown: {sorted(missing)}")
    return np.array([float(values[f.name]) for f in PARAMS])


@dataclass(frozen=True)
class SteadyState:
    """Steady drilling at an operating point (docs/model.md Section 5), SI units."""

    depth_of_cut_m: float  # per revolution, d0 = n u0
    chip_m: float  # per blade pass, u0
    rop_m_s: float
    bit_force_n: float
    contact_force_n: float  # wear-flat force g0 w_max
    wear_flat_mobilisation: float  # g0
    torque_on_bit_n_m: float
    twist_rad: float
    delay_s: float
    contact_compression_m: float  # e0 = W0 / k_R
    body_force_n: float = 0.0  # W_b, what the bit body bears above the founder point (M8b)


def steady_state(params: ModelParams, op: OperatingPoint) -> SteadyState:
    """Steady drilling: bit speed = table speed, bit force = WOB (docs/model.md Sec. 5), from the
    kernel's bit-rock law (:func:`drill_env.bitrock.steady_bit`).

    RGD: above the wear-flat threshold w_max = a l sigma the flats are fully mobilised and the
    chip is u0 = (W0 - w_max) / k_c; below it the flats carry the whole WOB and the bit does
    not penetrate (u0 = 0, g0 = W0 / w_max). Above the founder point w_max + k_c delta_e the chip
    stays at the cutters' exposure delta_e and the bit body bears the rest (M8b). The twist holds
    the torque on bit, the wall's (M10b form) and the mud drag c_tor Omega.
    """
    r = params.rock
    dq = params.derived()
    f0 = op.wob_n
    om = op.table_speed_rad_s
    u0, g0, wb, tb, t_wall = steady_bit(pack_params(params), f0, om)
    d0 = r.blades * u0
    twist = (tb + (t_wall if om > 0 else 0.0) + dq.torsional_damping_n_m_s_rad * om) / dq.torsional_stiffness_n_m_rad
    return SteadyState(
        depth_of_cut_m=d0,
        chip_m=u0,
        rop_m_s=om * d0 / (2 * math.pi),
        bit_force_n=f0,
        contact_force_n=g0 * r.wear_flat_force_max_n,
        wear_flat_mobilisation=g0,
        torque_on_bit_n_m=tb,
        twist_rad=twist,
        delay_s=2 * math.pi / (r.blades * om) if om > 0 else math.inf,
        contact_compression_m=f0 / r.rock_stiffness_n_m if r.rock_contact_enabled else 0.0,
        body_force_n=wb,
    )


_START_MODES = ("rest", "steady")
_PERTURB_KEYS = ("twist_rad", "x_m", "bit_speed_rad_s", "axial_velocity_m_s")


def _check_start(start: str, perturb: Mapping[str, float] | None) -> dict[str, float]:
    """Validate the start mode and the perturbation offsets; return the offsets as a dict."""
    if start not in _START_MODES:
        raise ValueError(f"start must be one of {list(_START_MODES)}, got {start!r}")
    perturb = dict(perturb or {})
    for k, v in perturb.items():
        if k not in _PERTURB_KEYS:
            raise ValueError(f"perturb: unknown key {k!r}; valid keys: {list(_PERTURB_KEYS)}")
        check_range(f"perturb[{k!r}]", v, -1e3, 1e3)
    return perturb


def _check_lumped(params: Sequence[ModelParams]) -> None:
    """BatchSimulator integrates the lumped model only: refuse ``string_model="distributed"``."""
    if any(isinstance(pp, ModelParams) and pp.string.string_model != "lumped" for pp in params):
        raise ValueError("BatchSimulator runs string_model='lumped'; use drill_env.distributed.DistributedSimulator "
                         "for string_model='distributed'")


class BatchSimulator:
    """State, history and parameters of a batch of independent scenarios.

    Args:
        params: one :class:`ModelParams` per scenario.
        ops: one :class:`OperatingPoint` per scenario (initial setpoints).
        dt_s: fixed integration step, s.
        start: ``"rest"`` (the paper's start: bit at rest on the rock under the static WOB,
            string untwisted, table starting at speed) or ``"steady"`` (steady drilling).
        perturb: optional offsets applied after seeding, keys ``twist_rad`` (table minus bit
            angle), ``x_m`` (axial), ``bit_speed_rad_s``, ``axial_velocity_m_s``.
    """

    def __init__(
        self,
        params: Sequence[ModelParams],
        ops: Sequence[OperatingPoint],
        dt_s: float = DEFAULT_DT_S,
        start: str = "rest",
        perturb: Mapping[str, float] | None = None,
    ) -> None:
        if len(params) != len(ops) or len(params) == 0:
            raise ValueError(f"params and ops must be non-empty and of equal length, got {len(params)} and {len(ops)}")
        _check_lumped(params)
        self.dt_s = check_range("dt_s", dt_s, 1e-6, 0.01, unit="s")
        perturb = _check_start(start, perturb)
        n = len(params)
        self.params = list(params)
        self.p = np.stack([pack_params(pp) for pp in params])
        nb = history_length()
        self.state = np.zeros((n, K.N_STATE))
        self.hist = np.zeros((n, nb, K.N_H))
        self.setpoints = np.zeros((n, 2))
        self.stats = np.zeros((n, K.N_STATS))
        for b, (pp, op) in enumerate(zip(params, ops)):
            if not isinstance(op, OperatingPoint):
                raise ValueError(f"ops[{b}] must be an OperatingPoint, got {type(op).__name__}")
            self._seed(b, pp, op, start, perturb)
        K.reset_stats(self.stats)

    def _seed(self, b: int, pp: ModelParams, op: OperatingPoint, start: str, perturb: Mapping[str, float]) -> None:
        """Seed state and history of scenario b with steady drilling at ``op`` (docs/model.md Sec. 7).

        History: steady drilling before t = 0, base surface S(theta) = d0 theta / (2 pi), so the
        real bottom S + p carries the paper's profile. The cutter tip is at depth 0 (phi = 0),
        the contact compressed by W0 / k_R, the hook placed so that the string force is W0.
        """
        ss = steady_state(pp, op)
        dq = pp.derived()
        st = self.state[b]
        dphi = self.p[b, P.DPHI]
        om = op.table_speed_rad_s
        om_hist = om if om > 0 else 0.1
        nb = self.hist.shape[1]
        k = np.arange(-(nb - 1), 1)
        theta = k * dphi
        self.hist[b, k % nb, K.H_Y] = ss.depth_of_cut_m * theta / (2 * math.pi)
        self.hist[b, k % nb, K.H_T] = theta / om_hist
        m = HISTORY_SAMPLES_PER_BLADE
        st[S.YSUM] = float(np.sum(self.hist[b, k[-m:] % nb, K.H_Y]))
        st[S.X] = ss.contact_compression_m
        st[S.E] = ss.contact_compression_m
        # the hook holds the string so that its force is W0 (with no rock, the bit hangs freely)
        st[S.XH] = st[S.X] + (op.wob_n / dq.axial_stiffness_n_m if pp.rock.rock_contact_enabled else 0.0)
        st[S.SB] = 0.0
        st[S.D] = ss.depth_of_cut_m
        st[S.KLAST] = 0.0
        st[S.WOBSET] = op.wob_n
        st[S.OMSET] = om
        st[S.OMRT] = om
        st[S.DIR] = 1.0
        st[S.F] = op.wob_n
        st[S.G] = ss.wear_flat_mobilisation
        st[S.TN] = 2 * math.pi / (pp.rock.blades * om_hist)
        if start == "steady" and om > 0:
            st[S.OM] = om
            st[S.V] = ss.rop_m_s
            st[S.Q] = ss.rop_m_s
            st[S.PHIRT] = ss.twist_rad
            st[S.STUCK] = 0.0
            st[S.TB] = ss.torque_on_bit_n_m
        else:
            st[S.STUCK] = 1.0
        if pp.top_drive.mode == "pi" and pp.top_drive.ki_n_m > 0:
            t_str = dq.torsional_stiffness_n_m_rad * (st[S.PHIRT] - st[S.PHI])
            st[S.INT] = t_str / pp.top_drive.ki_n_m
        st[S.PHIRT] += perturb.get("twist_rad", 0.0)
        st[S.X] += perturb.get("x_m", 0.0)
        st[S.V] += perturb.get("axial_velocity_m_s", 0.0)
        if perturb.get("bit_speed_rad_s", 0.0) != 0.0:
            st[S.OM] += perturb["bit_speed_rad_s"]
            st[S.STUCK] = 0.0
        self.setpoints[b] = (om, op.wob_n)

    def reset_scenario(
        self,
        b: int,
        params: ModelParams,
        op: OperatingPoint,
        start: str = "rest",
        perturb: Mapping[str, float] | None = None,
    ) -> None:
        """Replace scenario ``b`` by a new one (new parameters, fresh seeded state and history).

        The other scenarios are untouched (vector-env autoreset). Statistics of ``b`` are reset.
        """
        if not 0 <= b < self.n:
            raise ValueError(f"b must be in [0, {self.n - 1}], got {b}")
        if not isinstance(op, OperatingPoint):
            raise ValueError(f"op must be an OperatingPoint, got {type(op).__name__}")
        perturb = _check_start(start, perturb)
        _check_lumped([params])
        self.params[b] = params
        self.p[b] = pack_params(params)
        self.state[b] = 0.0
        self.hist[b] = 0.0
        self._seed(b, params, op, start, perturb)
        K.reset_stats(self.stats[b : b + 1])

    def update_params(self, b: int, params: ModelParams, slots: Sequence[str] | None = None) -> None:
        """Replace scenario ``b``'s parameters mid-run, keeping its state and history (e.g. the
        bit entering a new rock layer). The new values are packed by :func:`pack_params` (one
        copy of the formulas: ``P.KC`` follows ``P.EPS``); ``slots``: the ``schema.PARAMS``
        names to copy (default: all). ``self.params[b]`` becomes ``params``.
        """
        if not 0 <= b < self.n:
            raise ValueError(f"b must be in [0, {self.n - 1}], got {b}")
        _check_lumped([params])
        packed = pack_params(params)
        names = [f.name for f in PARAMS]
        if slots is None:
            self.p[b] = packed
        else:
            for name in slots:
                if name not in names:
                    raise ValueError(f"unknown parameter slot {name!r}; valid: {names}")
                j = getattr(P, name)
                self.p[b, j] = packed[j]
        self.params[b] = params

    @property
    def n(self) -> int:
        """Number of scenarios."""
        return self.p.shape[0]

    def set_setpoints(self, table_speed_rad_s: np.ndarray, wob_n: np.ndarray) -> None:
        """Set the setpoints (held until changed) for every scenario, rad/s and N."""
        sp = np.empty((self.n, 2))
        sp[:, 0] = table_speed_rad_s
        sp[:, 1] = wob_n
        if not np.all(np.isfinite(sp)):
            raise ValueError("setpoints must be finite")
        self.setpoints[:] = sp

    def advance(self, n_steps: int, rec_every: int = 0, reset_stats: bool = True, raise_on_error: bool = True) -> np.ndarray | None:
        """Advance every scenario by ``n_steps`` steps; return records if ``rec_every`` > 0.

        Records have shape (batch, n_steps // rec_every, N_REC) (fields ``schema.R``).
        Interval statistics of the call are in ``self.stats`` (fields ``schema.ST``).
        Raises :class:`SimulationError` if a scenario blew up (unless ``raise_on_error``
        is False; then check :meth:`errors`).
        """
        n_steps = int(n_steps)
        if n_steps < 0:
            raise ValueError(f"n_steps must be >= 0, got {n_steps}")
        if reset_stats:
            K.reset_stats(self.stats)
        n_rec = n_steps // rec_every if rec_every > 0 else 0
        rec = np.zeros((self.n, max(n_rec, 1) if rec_every > 0 else 1, K.N_REC))
        # small batches: the serial kernel (no thread pool is started, so the process stays fork-safe)
        kernel = K.advance_batch if self.n >= PARALLEL_MIN_BATCH else K.advance_batch_serial
        kernel(self.p, self.state, self.hist, self.setpoints, n_steps, self.dt_s, self.stats, rec, int(rec_every))
        if raise_on_error:
            self.check()
        return rec[:, :n_rec] if rec_every > 0 else None

    def errors(self) -> np.ndarray:
        """Error code per scenario (0: none)."""
        return self.state[:, S.ERR].astype(int)

    def check(self) -> None:
        """Raise :class:`SimulationError` if any scenario blew up."""
        check_state(self.state, lambda b: f"dt_s = {self.dt_s:g}", hint="; try a smaller step")


@dataclass(frozen=True)
class Trajectory:
    """Time series of one run, SI units, sampled every ``sample_dt_s`` seconds.

    The array fields are the kernel's record fields (``schema.RECORD``; each field's unit and
    meaning are there): ``t_s``, ``bit_depth_m`` (absolute bit depth X), ``axial_velocity_m_s``,
    ``x_m`` (bit depth relative to the hole bottom, the paper's x: bounce when x <= -s0),
    ``phi_rad``, ``bit_speed_rad_s``, ``table_angle_rad``, ``table_speed_rad_s``,
    ``wob_setpoint_n``, ``bit_force_n`` (downhole WOB), ``torque_on_bit_n_m``,
    ``depth_of_cut_m`` (Eq. 8), ``delay_s`` (Eq. 9), ``surface_torque_n_m``, ``stuck``,
    ``hole_depth_m`` (non-decreasing), ``string_force_n`` (hook-load WOB reading),
    ``wear_flat_mobilisation`` and ``body_force_n`` (what the bit body bears beyond the
    cutters' exposure). ``params``, ``op``: the inputs of the run.
    """

    t_s: np.ndarray
    bit_depth_m: np.ndarray
    axial_velocity_m_s: np.ndarray
    x_m: np.ndarray
    phi_rad: np.ndarray
    bit_speed_rad_s: np.ndarray
    table_angle_rad: np.ndarray
    table_speed_rad_s: np.ndarray
    wob_setpoint_n: np.ndarray
    bit_force_n: np.ndarray
    torque_on_bit_n_m: np.ndarray
    depth_of_cut_m: np.ndarray
    delay_s: np.ndarray
    surface_torque_n_m: np.ndarray
    stuck: np.ndarray
    hole_depth_m: np.ndarray
    string_force_n: np.ndarray
    wear_flat_mobilisation: np.ndarray
    body_force_n: np.ndarray
    params: ModelParams
    op: OperatingPoint
    dt_s: float
    sample_dt_s: float

    @property
    def profile_amplitude_m(self) -> float:
        """s0, m."""
        return self.params.rock.profile_amplitude_m

    @classmethod
    def from_records(cls, rec: np.ndarray, params: ModelParams, op: OperatingPoint, dt_s: float, sample_dt_s: float) -> Trajectory:
        """Build from a kernel record array of shape (n, N_REC): one array per ``schema.RECORD`` field."""
        arrays = {f.attr: rec[:, i].copy() for i, f in enumerate(RECORD)}
        return cls(**arrays, params=params, op=op, dt_s=dt_s, sample_dt_s=sample_dt_s)


def simulate(
    params: ModelParams | None = None,
    op: OperatingPoint | None = None,
    duration_s: float = 100.0,
    dt_s: float = DEFAULT_DT_S,
    sample_dt_s: float = 0.01,
    start: str = "rest",
    perturb: Mapping[str, float] | None = None,
    string_model: str | None = None,
) -> Trajectory:
    """Run one scenario and return its :class:`Trajectory`.

    Args:
        params: physical parameters (default: the paper's Table 1 at 4000 m, pipe "5 b").
        op: operating point, WOB (N) and table speed (rad/s) (default: Table 2).
        duration_s: simulated time, s, in (0, 1e5].
        dt_s: fixed integration step, s (default :data:`DEFAULT_DT_S`).
        sample_dt_s: output sampling interval, s; rounded to a whole number of steps.
        start: ``"rest"`` (the paper's start) or ``"steady"``; see :class:`BatchSimulator`.
        perturb: offsets from the start state; see :class:`BatchSimulator`.
        string_model: ``"lumped"`` or ``"distributed"`` (docs/model.md Section 13); default
            ``params.string.string_model``. The distributed model's step is its torsional CFL step,
            at most ``dt_s`` (:func:`drill_env.distributed.simulate`).

    Raises:
        ValueError: bad input (the message names the parameter and its valid range).
        SimulationError: the integration blew up.
    """
    params = ModelParams() if params is None else params
    op = OperatingPoint() if op is None else op
    if string_model is not None:
        params = params.with_(string_model=string_model)
    if params.string.string_model == "distributed":
        from .distributed import simulate as simulate_distributed  # it builds on this module

        return simulate_distributed(params, op, duration_s, dt_s, sample_dt_s, start, perturb)
    duration_s = check_range("duration_s", duration_s, 0, 1e5, lo_open=True, unit="s")
    dt_s = check_range("dt_s", dt_s, 1e-6, 0.01, unit="s")
    sample_dt_s = check_range("sample_dt_s", sample_dt_s, dt_s, max(duration_s, dt_s), unit="s")
    sim = BatchSimulator([params], [op], dt_s=dt_s, start=start, perturb=perturb)
    n_steps = int(round(duration_s / dt_s))
    every = max(1, int(round(sample_dt_s / dt_s)))
    rec = sim.advance(n_steps, rec_every=every)
    return Trajectory.from_records(rec[0], params, op, dt_s, every * dt_s)
