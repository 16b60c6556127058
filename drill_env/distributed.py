"""The distributed string model (``string_model="distributed"``, issue 15; docs/model.md Section 13).

The drill pipe carries torsional and axial waves (method of characteristics at the torsional CFL step,
:mod:`drill_env.wave_string`); the BHA hangs at its bottom on the bit-rock law of
:mod:`drill_env.bitrock`; the top drive (ideal table or PI speed loop) and the hook with its
auto-driller drive it from the top. This module builds the lines of a scenario
(:func:`build`), seeds them (:class:`DistributedSimulator`) and runs the compiled kernel
(:mod:`drill_env.distributed_kernel`); :func:`simulate` returns the lumped model's
:class:`~drill_env.simulator.Trajectory`, so every metric of :mod:`drill_env.metrics` applies.
``simulator.simulate(..., string_model="distributed")`` calls it.

The resolution follows the step: the torsional grid is the fewest cells whose CFL step L / (N_t c_t)
is at most ``dt_s`` (the lumped model's 2.5 ms by default), and the model's step is that CFL step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from . import distributed_kernel as DK
from . import kernel as K
from . import wave_string as ws
from .params import ModelParams, OperatingPoint, check_int, check_range
from .schema import PARAMS, P, S
from .simulator import (
    DEFAULT_DT_S,
    PARALLEL_MIN_BATCH,
    BatchSimulator,
    Trajectory,
    check_state,
    pack_params,
    steady_state,
)

__all__ = ["DistributedString", "DistributedSimulator", "build", "simulate"]


@dataclass(frozen=True)
class DistributedString:
    """The two wave lines of a scenario (docs/model.md W9-W14), SI units.

    Attributes:
        torsion: the torsional line (grid, impedance Z_t, mud drag c', BHA inertia I_b and drag c_b, top
            drive); its CFL step is the model's step.
        axial_cells: N_a, the axial line's length in steps: round(L / (c_a dt)) (W13).
        axial_impedance_n_s_m: Z_a = A_p sqrt(E rho).
        bha_mass_kg: m_b = rho A_c L_bha + C_A rho_mud (pi d_co^2 / 4) L_bha (the BHA and its added mud).
        bha_damping_n_s_m: c_d (Table 1) at the BHA; the pipe's radiation is in the waves (no Z_a here).
        axial_top: the axial line's top, ``"absorbing"`` (W12a) or ``"hook"`` (W12) (``StringParams.axial_top``).
    """

    torsion: ws.WaveLine
    axial_cells: int
    axial_impedance_n_s_m: float
    bha_mass_kg: float
    bha_damping_n_s_m: float
    axial_top: str = "absorbing"

    @property
    def dt_s(self) -> float:
        """The model's step, the torsional CFL step L / (N_t c_t), s."""
        return self.torsion.dt_s

    @property
    def axial_travel_time_s(self) -> float:
        """The axial line's one-way travel time N_a dt (L / c_a rounded to whole steps), s."""
        return self.axial_cells * self.dt_s

    def axial_params(self) -> np.ndarray:
        """The kernel's axial parameter vector (``distributed_kernel.DP``)."""
        dp = np.zeros(DK.N_DP)
        dp[DK.DP.ZA] = self.axial_impedance_n_s_m
        dp[DK.DP.MB] = self.bha_mass_kg
        dp[DK.DP.CD] = self.bha_damping_n_s_m
        dp[DK.DP.TOP] = DK.AXIAL_TOP_ABSORBING if self.axial_top == "absorbing" else DK.AXIAL_TOP_HOOK
        return dp


def _check_supported(params: ModelParams) -> None:
    """Refuse the lumped-only options (one-line ``ValueError`` naming the parameter)."""
    s = params.string
    if s.string_damping_ratio != 0.0:
        raise ValueError(f"string_damping_ratio must be 0 with string_model='distributed' (a lumped modal damping), "
                         f"got {s.string_damping_ratio!r}")
    if s.wall_friction_n_m_per_m != 0.0:
        raise ValueError(f"wall_friction_n_m_per_m must be 0 with string_model='distributed' (lumped on I_tor), "
                         f"got {s.wall_friction_n_m_per_m!r}")
    if s.axial_mass_model != "physical":
        raise ValueError(f"axial_mass_model must be 'physical' with string_model='distributed', got {s.axial_mass_model!r}")


def _split_twist(perturb: Mapping[str, float] | None) -> tuple[dict[str, float], float]:
    """The lumped seed's perturbations and the pipe's uniform twist ``perturb['twist_rad']``, rad."""
    perturb = dict(perturb or {})
    return perturb, check_range("perturb['twist_rad']", perturb.pop("twist_rad", 0.0), -1e3, 1e3)


def build(params: ModelParams, dt_s: float = DEFAULT_DT_S, n_cells: int | None = None) -> DistributedString:
    """The wave lines of a scenario (docs/model.md W9-W13).

    Args:
        params: the scenario; ``torsional_damping_scale`` scales the mud drag c' and c_b as it scales
            the lumped c_tor.
        dt_s: largest model step, s: N_t = ceil(L / (c_t dt_s)) (``wave_string.default_cells``).
        n_cells: N_t, overriding ``dt_s``.
    """
    _check_supported(params)
    dt_s = check_range("dt_s", dt_s, 1e-5, 0.01, unit="s")
    s = params.string
    c_t = math.sqrt(s.shear_modulus_pa / s.steel_density_kg_m3)
    n = ws.default_cells(s.length_m, c_t, dt_s) if n_cells is None else check_int("n_cells", n_cells, 2, 10**7)
    line = ws.torsional_line(params, n_cells=n)
    k = s.torsional_damping_scale
    line = line.with_(drag_per_length=k * line.drag_per_length, bit_damping=k * line.bit_damping)
    c_a = math.sqrt(s.youngs_modulus_pa / s.steel_density_kg_m3)
    n_a = max(2, int(round(s.length_m / (c_a * line.dt_s))))
    ax = ws.axial_line(params, n_cells=n_a)
    return DistributedString(line, n_a, ax.impedance, ax.bit_inertia, ax.bit_damping, s.axial_top)


class DistributedSimulator:
    """State of a batch of distributed-string scenarios (the interface of
    :class:`~drill_env.simulator.BatchSimulator`: ``state``, ``hist``, ``setpoints``, ``stats``,
    :meth:`advance`, :meth:`check`, :meth:`reset_scenario`, :meth:`update_params`), advanced by one compiled loop over the scenarios
    (``distributed_kernel.advance_batch``; each scenario has its own grid and step).

    Args:
        params, ops, dt_s, start, perturb: as :class:`BatchSimulator` (``twist_rad`` is a uniform
            twist of the pipe: its torque k_tor x twist added to both waves).
        n_cells: N_t for every scenario (default from ``dt_s``).
    """

    def __init__(self, params: Sequence[ModelParams], ops: Sequence[OperatingPoint], dt_s: float = DEFAULT_DT_S,
                 start: str = "rest", perturb: Mapping[str, float] | None = None, n_cells: int | None = None) -> None:
        if len(params) != len(ops) or len(params) == 0:
            raise ValueError(f"params and ops must be non-empty and of equal length, got {len(params)} and {len(ops)}")
        self._dt_s, self._n_cells = dt_s, n_cells
        self.strings = [build(pp, dt_s, n_cells) for pp in params]
        perturb, twist = _split_twist(perturb)
        lumped = [pp.with_(string_model="lumped") for pp in params]
        seed = BatchSimulator(lumped, ops, dt_s=self.strings[0].dt_s, start=start, perturb=perturb)
        self.params = list(params)
        self.p, self.state, self.hist, self.setpoints, self.stats = seed.p, seed.state, seed.hist, seed.setpoints, seed.stats
        rings = [self._seed(b, pp, op, line, start, twist) for b, (pp, op, line) in enumerate(zip(params, ops, self.strings))]
        self.wp = np.stack([line.torsion.pack() for line in self.strings])
        self.dp = np.stack([line.axial_params() for line in self.strings])
        self._lay_out(rings)
        self.ds = np.zeros((len(params), DK.N_DS))
        self.wave_rec = np.zeros((len(params), 0, DK.N_DR))

    def _lay_out(self, rings: Sequence[tuple[np.ndarray, ...]]) -> None:
        """The rings of all scenarios end to end, with their offsets and the drag stations (the
        compiled batch loop slices them by offset)."""
        self.t_off = np.cumsum([0] + [line.torsion.n_cells for line in self.strings]).astype(np.int64)
        self.a_off = np.cumsum([0] + [line.axial_cells for line in self.strings]).astype(np.int64)
        self.td, self.tu, self.ad, self.au = (np.concatenate([r[j] for r in rings]) for j in range(4))
        stations = [line.torsion.stations() for line in self.strings]
        self.stations = np.concatenate(stations).astype(np.int64)
        self.s_off = np.cumsum([0] + [st.size for st in stations]).astype(np.int64)

    def _check_b(self, b: int) -> None:
        if not (isinstance(b, (int, np.integer)) and 0 <= b < self.n):
            raise ValueError(f"b must be an integer in [0, {self.n - 1}], got {b!r}")

    def reset_scenario(self, b: int, params: ModelParams, op: OperatingPoint, start: str = "rest",
                       perturb: Mapping[str, float] | None = None) -> None:
        """Replace scenario ``b`` by a new one (its own grid and step, freshly seeded waves, state and
        history, statistics and energy ledger reset), as :meth:`BatchSimulator.reset_scenario`: it then
        runs bitwise as a new simulator of that scenario alone; the other scenarios are untouched."""
        self._check_b(b)
        if not isinstance(op, OperatingPoint):
            raise ValueError(f"op must be an OperatingPoint, got {type(op).__name__}")
        line = build(params, self._dt_s, self._n_cells)
        perturb, twist = _split_twist(perturb)
        seed = BatchSimulator([params.with_(string_model="lumped")], [op], dt_s=line.dt_s, start=start, perturb=perturb)
        rings = [tuple(r.copy() for r in self.rings(k)) for k in range(self.n)]
        self.params[b], self.strings[b] = params, line
        for mine, new in ((self.p, seed.p), (self.state, seed.state), (self.hist, seed.hist),
                          (self.setpoints, seed.setpoints), (self.stats, seed.stats)):
            mine[b] = new[0]
        rings[b] = self._seed(b, params, op, line, start, twist)
        self.wp[b], self.dp[b], self.ds[b] = line.torsion.pack(), line.axial_params(), 0.0
        self._lay_out(rings)

    def update_params(self, b: int, params: ModelParams, slots: Sequence[str] | None = None) -> None:
        """Replace scenario ``b``'s parameters mid-run, keeping its state, waves and history (e.g. the
        bit entering a new rock layer), as :meth:`BatchSimulator.update_params` (``slots``: the
        ``schema.PARAMS`` names to copy, default all). Parameters that change the wave lines (string,
        mud, top drive: re-gridding would lose the waves) are refused: use :meth:`reset_scenario`."""
        self._check_b(b)
        if build(params, self._dt_s, self._n_cells) != self.strings[b]:
            raise ValueError(f"update_params: params change scenario {b}'s wave lines (string, mud or top drive); "
                             "only the bit-rock law and the rig's setpoint limits can change mid-run: use reset_scenario")
        packed = pack_params(params)
        names = [f.name for f in PARAMS]
        for name in names if slots is None else slots:
            if name not in names:
                raise ValueError(f"unknown parameter slot {name!r}; valid: {names}")
            self.p[b, getattr(P, name)] = packed[getattr(P, name)]
        self.params[b] = params

    def rings(self, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Views of scenario b's rings: torsional w+, w- (N_t), axial w+, w- (N_a), N m and N."""
        t0, t1, a0, a1 = self.t_off[b], self.t_off[b + 1], self.a_off[b], self.a_off[b + 1]
        return self.td[t0:t1], self.tu[t0:t1], self.ad[a0:a1], self.au[a0:a1]

    def _seed(self, b: int, pp: ModelParams, op: OperatingPoint, line: DistributedString, start: str,
              twist: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The waves of scenario b (docs/model.md W14): steady rotation against the steady torque on
        bit (uniform speed, torque rising by the mud drag), or at rest; the static WOB F0 (0 off the
        rock) in the axial line, moving at ROP when steady; the twist and the PI integral to match."""
        st = self.state[b]
        tl = line.torsion
        om = op.table_speed_rad_s if start == "steady" else 0.0
        tw = ws.steady_state(tl, om, steady_state(pp, op).torque_on_bit_n_m) if om > 0 else ws.rest_state(tl)
        kick = pp.derived().torsional_stiffness_n_m_rad * twist
        td, tu = tw.down + kick, tw.up + kick
        tau, _ = tw.profile(tl)
        st[S.PHIRT] = st[S.PHI] + float(np.sum(tau)) * tl.dx_m / (pp.string.shear_modulus_pa * pp.derived().pipe_polar_moment_m4)
        st[S.PHIRT] += twist
        st[S.INT] = tw.s[ws.WS.INT]
        f0 = op.wob_n if pp.rock.rock_contact_enabled else 0.0
        za, v0 = line.axial_impedance_n_s_m, st[S.Q]
        return td, tu, np.full(line.axial_cells, f0 + za * v0), np.full(line.axial_cells, f0 - za * v0)

    @property
    def n(self) -> int:
        """Number of scenarios."""
        return self.p.shape[0]

    @property
    def dt_s(self) -> float:
        """The model step of scenario 0, s (each scenario has its own: ``strings[b].dt_s``)."""
        return self.strings[0].dt_s

    def steps_to(self, t_s: float | np.ndarray) -> np.ndarray:
        """Steps that bring each scenario from its time ``state[b, S.T]`` nearest to ``t_s`` (or
        ``t_s[b]``), s, in its own step: round((t_s - t_b) / dt_b), at least 0 (int64). Advancing by
        them interval after interval keeps every scenario within half its step of the target time."""
        dt = np.array([line.dt_s for line in self.strings])
        return np.maximum(np.rint((t_s - self.state[:, S.T]) / dt), 0).astype(np.int64)

    def set_setpoints(self, table_speed_rad_s: np.ndarray, wob_n: np.ndarray) -> None:
        """Set the setpoints (held until changed), rad/s and N."""
        sp = np.empty((self.n, 2))
        sp[:, 0], sp[:, 1] = table_speed_rad_s, wob_n
        if not np.all(np.isfinite(sp)):
            raise ValueError("setpoints must be finite")
        self.setpoints[:] = sp

    def advance(self, n_steps: int | Sequence[int], rec_every: int = 0, reset_stats: bool = True,
                raise_on_error: bool = True) -> np.ndarray | None:
        """Advance scenario b by ``n_steps`` (or ``n_steps[b]``) of its own step (``strings[b].dt_s``);
        records (batch, max n_steps // rec_every, N_REC) as :meth:`BatchSimulator.advance`, the boundary
        waves of the same rows in ``self.wave_rec`` (``distributed_kernel.DR``). Batches of at least
        ``simulator.PARALLEL_MIN_BATCH`` run in parallel."""
        steps = np.broadcast_to(np.asarray(n_steps), (self.n,))
        if steps.dtype.kind not in "iu" or np.any(steps < 0):
            raise ValueError(f"n_steps must be integers >= 0, got {n_steps!r}")
        steps = np.ascontiguousarray(steps, dtype=np.int64)
        if reset_stats:
            K.reset_stats(self.stats)
        n_rec = int(steps.max()) // rec_every if rec_every > 0 else 0
        rec = np.zeros((self.n, max(n_rec, 1), K.N_REC))
        wrec = np.zeros((self.n, max(n_rec, 1), DK.N_DR))
        kernel = DK.advance_batch if self.n >= PARALLEL_MIN_BATCH else DK.advance_batch_serial
        kernel(self.p, self.wp, self.dp, self.state, self.hist, self.td, self.tu, self.ad, self.au, self.t_off, self.a_off,
               self.ds, self.stations, self.s_off, self.setpoints, steps, self.stats, rec, wrec, int(rec_every))
        self.wave_rec = wrec[:, :n_rec]
        if raise_on_error:
            self.check()
        return rec[:, :n_rec] if rec_every > 0 else None

    def errors(self) -> np.ndarray:
        """Error code per scenario (0: none)."""
        return self.state[:, S.ERR].astype(int)

    def check(self) -> None:
        """Raise :class:`SimulationError` if any scenario blew up."""
        check_state(self.state, lambda b: f"distributed string, dt_s = {self.strings[b].dt_s:g}")

    def energies(self, b: int = 0) -> dict[str, float]:
        """Stored energies of scenario b, J (docs/model.md W14): ``pipe_torsion`` dt / (4 Z_t) sum(w+^2 + w-^2),
        ``pipe_axial`` likewise with Z_a, ``bha_torsion`` I_b phi'^2 / 2, ``bha_axial``
        m_b X'^2 / 2 + k_R e^2 / 2, ``top_drive`` J_td Omega^2 / 2 (PI top only)."""
        line, st = self.strings[b], self.state[b]
        td, tu, ad, au = self.rings(b)
        tl = line.torsion
        pi = tl.top_mode == "pi"
        return {
            "pipe_torsion": float(tl.dt_s / (4 * tl.impedance) * (td @ td + tu @ tu)),
            "pipe_axial": float(tl.dt_s / (4 * line.axial_impedance_n_s_m) * (ad @ ad + au @ au)),
            "bha_torsion": 0.5 * tl.bit_inertia * st[S.OM] ** 2,
            "bha_axial": 0.5 * line.bha_mass_kg * st[S.V] ** 2 + 0.5 * self.params[b].rock.rock_stiffness_n_m * st[S.E] ** 2,
            "top_drive": 0.5 * tl.top_inertia * st[S.OMRT] ** 2 if pi else 0.0,
        }

    def ledger(self, b: int = 0) -> dict[str, float]:
        """The energy ledger of scenario b since its start (``distributed_kernel.DS``), J, by lower-case name."""
        return {name.lower(): float(self.ds[b, i]) for i, name in enumerate(DK.DS._fields)}


def simulate(params: ModelParams, op: OperatingPoint, duration_s: float = 100.0, dt_s: float = DEFAULT_DT_S,
             sample_dt_s: float = 0.01, start: str = "rest", perturb: Mapping[str, float] | None = None,
             n_cells: int | None = None) -> Trajectory:
    """Run one distributed-string scenario; the :class:`Trajectory` of the lumped model (its ``dt_s`` the
    model's step, the torsional CFL step <= ``dt_s``). Arguments as :func:`simulator.simulate`; ``n_cells``
    sets N_t."""
    duration_s = check_range("duration_s", duration_s, 0, 1e5, lo_open=True, unit="s")
    sim = DistributedSimulator([params], [op], dt_s=dt_s, start=start, perturb=perturb, n_cells=n_cells)
    dt = sim.dt_s
    sample_dt_s = check_range("sample_dt_s", sample_dt_s, min(dt_s, dt), max(duration_s, dt_s), unit="s")
    every = max(1, int(round(sample_dt_s / dt)))
    rec = sim.advance(int(round(duration_s / dt)), rec_every=every)
    return Trajectory.from_records(rec[0], params, op, dt, every * dt)
