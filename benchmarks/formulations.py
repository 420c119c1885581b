"""Reference formulations of the matching programs, for benchmarks only.

The same programs that uavcharge solves exactly, written the way a user of a modelling layer
would write them from the paper (Sec. III, eq. 2-4 and eq. 13-18 with Theorem 2):

- in cvxpy, solved by its default MILP backend (HiGHS), and
- as a plain ``scipy.optimize.milp`` call (also HiGHS).

Stage 1 is eq. (2)-(4): maximize sum (E_j - e_j) x_(k,j) over the eligible pairs (reachable
within u^c, trip affordable) with at most n_k^t drones per tower and one tower per drone.

Stage 2 is the urgency-weighted max-energy program over the eligible pairs p = (i, j), with
the sent energy e_p and the match x_p as variables and the paper's big-M link (Theorem 2 read
per pair, M = E_i - e_i)::

    max  sum_p w_i eta_p e_p                 w_i = u^m / max(time-to-drop_i, u^m)
    s.t. sum_(p in i) eta_p e_p <= E_i - e_i     (14)
         eta_p e_p <= (E_i - e_i) x_p            (13), Theorem 2
         sum_(p in i) x_p <= n_i^m               (15)
         sum_(p in j) x_p <= 1                   (16)
         sum_(p in j) e_p <= e_j^c               (17)
         0 <= e_p <= e^max_p, x_p in {0, 1}      (18), the pair limit of stage2_pair_limits

Both references get the same HiGHS settings as uavcharge's own MILP (relative gap 1e-7, one
thread) and a time limit; the build (program assembly, and for cvxpy the compilation) is
timed apart from the solve.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.optimize import Bounds, LinearConstraint, milp

from uavcharge.matching import Stage1Instance, Stage2Instance, stage1_eligible
from uavcharge.matching import stage2_pair_limits as pair_limits
from uavcharge.matching.milp import MIP_REL_GAP

__all__ = [
    "SOLVERS",
    "RefOutcome",
    "Solved",
    "Stage1Program",
    "Stage2Program",
    "build",
    "build_task",
    "program",
    "solve_reference",
    "solve_task",
    "stage1_program",
    "stage2_program",
    "warm_up",
]

# uavcharge's own HiGHS settings (matching/milp.py): the same gap, one thread
HIGHS_OPTIONS = {"mip_rel_gap": MIP_REL_GAP, "threads": 1}
FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True, slots=True)
class Solved:
    """What a reference solve proved. ``bound`` is its upper bound (nan when none is known).

    ``status`` is "optimal" (proven within the relative gap), "feasible" (stopped by the time
    limit with an incumbent), "timeout" (stopped without one) or "error".
    """

    status: str
    objective: float
    bound: float
    message: str = ""


@dataclass(frozen=True, slots=True)
class RefOutcome:
    """A reference solve with its build and solve times."""

    solver: str
    solved: Solved
    build_s: float
    solve_s: float


@dataclass(frozen=True, slots=True)
class Stage1Program:
    """Eq. (2)-(4) over the eligible pairs; ``gain`` is E_j - e_j of each pair's drone."""

    pair_row: IntArray
    pair_col: IntArray
    gain: FloatArray
    plates: FloatArray  # [n_towers]
    shape: tuple[int, int]


@dataclass(frozen=True, slots=True)
class Stage2Program:
    """Eq. (13)-(18) over the eligible pairs (see the module docstring)."""

    pair_row: IntArray
    pair_col: IntArray
    weight: FloatArray  # [n_pairs] w_i eta_p: objective per joule sent
    eta: FloatArray  # [n_pairs] eta_i eta_j
    max_send_j: FloatArray  # [n_pairs] e^max_p
    room_j: FloatArray  # [n_mbs] E_i - e_i
    plates: FloatArray  # [n_mbs]
    charger_j: FloatArray  # [n_chg] e_j^c
    shape: tuple[int, int]


def stage1_program(inst: Stage1Instance) -> Stage1Program:
    """The data of eq. (2)-(4) from a stage-1 instance."""
    rows, cols = np.nonzero(stage1_eligible(inst))
    gap = inst.charger_capacity_j - inst.charger_energy_j
    return Stage1Program(rows, cols, gap[cols], inst.tower_plates.astype(float), inst.shape)


def stage2_program(inst: Stage2Instance) -> Stage2Program:
    """The data of eq. (13)-(18) from a stage-2 instance."""
    eligible, max_send = pair_limits(inst)
    rows, cols = np.nonzero(eligible)
    eta = inst.mbs_eta[rows] * inst.charger_eta[cols]
    tau_s = (inst.mbs_energy_j - inst.mbs_reserve_j) / inst.mbs_power_w
    urgency = inst.phase_s / np.maximum(tau_s, inst.phase_s)
    return Stage2Program(
        pair_row=rows,
        pair_col=cols,
        weight=urgency[rows] * eta,
        eta=eta,
        max_send_j=max_send[rows, cols],
        room_j=np.maximum(inst.mbs_capacity_j - inst.mbs_energy_j, 0.0),
        plates=inst.mbs_plates.astype(float),
        charger_j=inst.charger_energy_j,
        shape=inst.shape,
    )


def _incidence(index: IntArray, n: int) -> sp.csr_array:
    """[n, n_pairs] 0/1 matrix with a one at (index[p], p)."""
    n_pairs = index.size
    return sp.csr_array((np.ones(n_pairs), (index, np.arange(n_pairs))), shape=(n, n_pairs))


# --------------------------------------------------------------------------- cvxpy
def _cvxpy_stage1(prog: Stage1Program):
    import cvxpy as cp

    x = cp.Variable(prog.gain.size, boolean=True)
    rows = _incidence(prog.pair_row, prog.shape[0])
    cols = _incidence(prog.pair_col, prog.shape[1])
    constraints = [rows @ x <= prog.plates, cols @ x <= 1.0]  # (3), (4)
    return cp.Problem(cp.Maximize(prog.gain @ x), constraints)


def _cvxpy_stage2(prog: Stage2Program):
    import cvxpy as cp

    n_pairs = prog.eta.size
    x = cp.Variable(n_pairs, boolean=True)
    e = cp.Variable(n_pairs, bounds=[np.zeros(n_pairs), prog.max_send_j])  # (18)
    rows = _incidence(prog.pair_row, prog.shape[0])
    cols = _incidence(prog.pair_col, prog.shape[1])
    received = cp.multiply(prog.eta, e)
    constraints = [
        rows @ received <= prog.room_j,  # (14)
        received <= cp.multiply(prog.room_j[prog.pair_row], x),  # (13), Theorem 2
        rows @ x <= prog.plates,  # (15)
        cols @ x <= 1.0,  # (16)
        cols @ e <= prog.charger_j,  # (17)
    ]
    return cp.Problem(cp.Maximize(prog.weight @ e), constraints)


def _build_cvxpy(prog: Stage1Program | Stage2Program) -> Callable[[float], Solved]:
    """Construct the cvxpy problem and compile it for HiGHS (solve reuses the compilation)."""
    import cvxpy as cp

    problem = _cvxpy_stage1(prog) if isinstance(prog, Stage1Program) else _cvxpy_stage2(prog)
    problem.get_problem_data(cp.HIGHS)

    def solve(time_limit_s: float) -> Solved:
        options = {"time_limit": float(time_limit_s), **HIGHS_OPTIONS}
        try:
            problem.solve(solver=cp.HIGHS, **options)
        except cp.SolverError as exc:
            return Solved("error", np.nan, np.nan, str(exc))
        info = problem.solver_stats.extra_stats
        has_x = info.primal_solution_status == _FEASIBLE and problem.value is not None
        optimal = problem.status == cp.OPTIMAL
        value = float(problem.value) if has_x else np.nan
        # cvxpy hands HiGHS min -objective: its dual bound is minus an upper bound
        bound = value if optimal else -float(info.mip_dual_bound)
        return Solved(_status(optimal, has_x), value, bound, str(problem.status))

    return solve


# --------------------------------------------------------------------------- scipy
def _scipy_stage1(prog: Stage1Program):
    rows = _incidence(prog.pair_row, prog.shape[0])
    cols = _incidence(prog.pair_col, prog.shape[1])
    a = sp.vstack([rows, cols], format="csc")
    upper = np.r_[prog.plates, np.ones(prog.shape[1])]  # (3), (4)
    n = prog.gain.size
    return -prog.gain, LinearConstraint(a, -np.inf, upper), Bounds(0, 1), np.ones(n)


def _scipy_stage2(prog: Stage2Program):
    n = prog.eta.size
    n_mbs, n_chg = prog.shape
    rows = _incidence(prog.pair_row, n_mbs)
    cols = _incidence(prog.pair_col, n_chg)
    zero_m, zero_c = sp.csr_array((n_mbs, n)), sp.csr_array((n_chg, n))
    eta = sp.diags_array(prog.eta)
    a = sp.block_array(  # columns: x (n), then e (n)
        [
            [zero_m, rows @ eta],  # (14)
            [-sp.diags_array(prog.room_j[prog.pair_row]), eta],  # (13), Theorem 2
            [rows, zero_m],  # (15)
            [cols, zero_c],  # (16)
            [zero_c, cols],  # (17)
        ],
        format="csc",
    )
    upper = np.r_[prog.room_j, np.zeros(n), prog.plates, np.ones(n_chg), prog.charger_j]
    bounds = Bounds(np.zeros(2 * n), np.r_[np.ones(n), prog.max_send_j])  # (18)
    c = -np.r_[np.zeros(n), prog.weight]
    integrality = np.r_[np.ones(n), np.zeros(n)]
    return c, LinearConstraint(a, -np.inf, upper), bounds, integrality


def _build_scipy(prog: Stage1Program | Stage2Program) -> Callable[[float], Solved]:
    """Assemble the sparse program for ``scipy.optimize.milp``."""
    assemble = _scipy_stage1 if isinstance(prog, Stage1Program) else _scipy_stage2
    c, constraints, bounds, integrality = assemble(prog)

    def solve(time_limit_s: float) -> Solved:
        options = {"time_limit": float(time_limit_s), "disp": False, **HIGHS_OPTIONS}
        with warnings.catch_warnings():  # threads is passed on to HiGHS, with a warning
            warnings.simplefilter("ignore", RuntimeWarning)
            res = milp(
                c, integrality=integrality, bounds=bounds, constraints=constraints, options=options
            )
        has_x = res.x is not None and res.fun is not None
        value = -float(res.fun) if has_x else np.nan
        bound = -float(res.mip_dual_bound) if res.mip_dual_bound is not None else np.nan
        return Solved(_status(res.status == 0, has_x), value, bound, str(res.message))

    return solve


def _status(optimal: bool, has_solution: bool) -> str:
    if optimal:
        return "optimal"
    return "feasible" if has_solution else "timeout"


# --------------------------------------------------------------------------- entry points
_FEASIBLE = 2  # HiGHS kSolutionStatusFeasible
SOLVERS: dict[str, Callable[[Stage1Program | Stage2Program], Callable[[float], Solved]]] = {
    "cvxpy": _build_cvxpy,
    "scipy": _build_scipy,
}


def program(inst: Stage1Instance | Stage2Instance) -> Stage1Program | Stage2Program:
    """The reference program of an instance of either stage."""
    return stage1_program(inst) if isinstance(inst, Stage1Instance) else stage2_program(inst)


def build(solver: str, inst: Stage1Instance | Stage2Instance) -> Callable[[float], Solved]:
    """The program of ``inst`` built for ``solver``; call the result with a time limit."""
    return SOLVERS[solver](program(inst))


def solve_reference(
    solver: str, inst: Stage1Instance | Stage2Instance, time_limit_s: float
) -> RefOutcome:
    """Build and solve in this process, timing both."""
    t0 = time.perf_counter()
    solve = build(solver, inst)
    t1 = time.perf_counter()
    solved = solve(time_limit_s)
    return RefOutcome(solver, solved, t1 - t0, time.perf_counter() - t1)


# Worker tasks: build, then solve what was built (it stays in the worker between the two).
_BUILT: dict[str, Callable[[float], Solved]] = {}


def build_task(solver: str, inst: Stage1Instance | Stage2Instance) -> float:
    """Build in a worker; returns the build time in seconds."""
    _BUILT.clear()
    t0 = time.perf_counter()
    _BUILT["solve"] = build(solver, inst)
    return time.perf_counter() - t0


def solve_task(time_limit_s: float) -> tuple[Solved, float]:
    """Solve what :func:`build_task` built; returns the outcome and the solve time."""
    solve = _BUILT.pop("solve")
    t0 = time.perf_counter()
    solved = solve(time_limit_s)
    return solved, time.perf_counter() - t0


def warm_up(solver: str) -> None:
    """Import the modelling layer and solve tiny programs of both stages (untimed)."""
    from uavcharge.matching import random_stage1_instance, random_stage2_instance

    rng = np.random.default_rng(12345)
    for inst in (
        random_stage1_instance(rng, 2, 6),
        random_stage2_instance(rng, 3, 6, plates=1),
        random_stage2_instance(rng, 3, 6, plates=2),
    ):
        solve_reference(solver, inst, 5.0)
