"""Run a policy so that a run never crashes on a solver: time limit, verification, fallback.

A policy's solver returns only a :class:`Solution` (the matching, its status); the energy of
each pair follows from the stage's rule (stage 1: eq. 4; stage 2: fill_energy), and the
objective from the policy's definition, so every policy is measured the same way.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from uavcharge.matching.allocate import fill_energy
from uavcharge.matching.instance import (
    IntArray,
    MatchResult,
    SolveStatus,
    Stage1Instance,
    Stage2Instance,
)
from uavcharge.matching.verify import (
    Stage1Arrays,
    Stage2Arrays,
    min_time_to_drop_s,
    received_j,
    stage1_objective,
    stage2_objective,
    verify_stage1,
    verify_stage2,
)

__all__ = ["Solution", "TimeUp", "check_time", "finish", "guarded"]

Instance = Stage1Instance | Stage2Instance
Arrays = Stage1Arrays | Stage2Arrays


class TimeUp(RuntimeError):
    """The time limit passed before the solver had a feasible answer of its own."""


@dataclass(frozen=True, slots=True)
class Solution:
    assignment: IntArray
    status: SolveStatus
    message: str = ""
    extra: dict[str, float] = field(default_factory=dict)


def check_time(deadline: float, step: str) -> None:
    """Raise :class:`TimeUp` if ``deadline`` (a perf_counter value) has passed."""
    if time.perf_counter() > deadline:
        raise TimeUp(f"time limit reached before {step}")


def guarded(
    inst: Instance,
    policy: str,
    time_limit_s: float,
    solve: Callable[[float, Arrays], Solution],
    fallback: Callable[[Arrays], IntArray],
    arrays: Arrays | None = None,
    fallback_name: str = "greedy-best",
) -> MatchResult:
    """``solve(deadline, arrays)``, map back, verify; on any failure ``fallback(arrays)``.

    ``arrays`` holds the instance's derived arrays, shared by the solver, the energy and the
    verification (given when the caller has them: ``PolicyContext.arrays``). The fallback (the
    ``fallback_name`` policy, greedy-best unless said)'s result has status "fallback" and a
    message saying why.
    """
    t0 = time.perf_counter()
    if arrays is None:
        arrays = Stage1Arrays(inst) if isinstance(inst, Stage1Instance) else Stage2Arrays(inst)
    try:
        # The limit covers the whole call: keep a margin for mapping back and verifying.
        deadline = t0 + time_limit_s - min(0.05 * time_limit_s, 0.5)
        result = finish(inst, policy, solve(deadline, arrays), t0, arrays)
        if isinstance(arrays, Stage1Arrays):
            problems = verify_stage1(inst, result, arrays)
        else:
            problems = verify_stage2(inst, result, arrays)
        if problems:
            raise RuntimeError(f"solution fails verification: {'; '.join(problems[:3])}")
        return result
    except Exception as exc:  # a solver problem must never end a run
        why = f"{type(exc).__name__}: {exc}; the {fallback_name} matching is used"
        return finish(inst, policy, Solution(fallback(arrays), "fallback", why), t0, arrays)


def finish(inst: Instance, policy: str, sol: Solution, t0: float, arrays: Arrays) -> MatchResult:
    """Energy per pair, objective and summary figures of a matching."""
    a = np.asarray(sol.assignment, dtype=np.int64)
    matched = (a >= 0).nonzero()[0]
    energy = np.zeros(a.shape[0])
    extra = dict(sol.extra)
    if isinstance(arrays, Stage1Arrays):
        energy[matched] = arrays.delivery[a[matched], matched]
        objective = stage1_objective(inst, a)
        extra["delivered_j"] = float(energy.sum())
    else:
        energy = fill_energy(inst, a, arrays.limits)
        objective = stage2_objective(inst, policy, a, energy, arrays)
        received = received_j(inst, a, energy)
        extra["received_j"] = float(received.sum())
        extra["min_time_to_drop_s"] = min_time_to_drop_s(inst, received)
    return MatchResult(
        status=sol.status,
        assignment=a,
        energy_j=energy,
        objective=objective,
        policy=policy,
        solve_time_s=time.perf_counter() - t0,
        message=sol.message,
        extra=extra,
    )
