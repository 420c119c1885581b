"""Linear programs assembled in numpy blocks and solved by HiGHS, with a verified dual bound.

Columns and rows are added as whole arrays (one block per family of variables or
constraints), so a formulation reads like its equations and needs no per-drone Python loop.
Every column has finite bounds: then any row multipliers y give an upper bound on the maximum
(the Lagrangian over the box, below), so a solver's duals are checked, not trusted.
"""

from __future__ import annotations

from dataclasses import dataclass

import highspy
import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from uavcharge.matching.milp import highs_model, run_highs

__all__ = ["LinearProgram", "LpBuilder", "LpSolution", "LpVerificationError"]

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]

# A point counts as feasible within this tolerance relative to each row's magnitude, and its
# objective as proved optimal when the duals' bound is this close relative to the model's scale.
FEAS_TOL = 1e-6
# From about this many columns a cold interior-point solve beats the dual simplex (measured
# on the coverage relaxation: 6.5 s against 35 s at 1.3e4 columns, slower below 1e3).
IPM_MIN_COLS = 3_000


class LpVerificationError(RuntimeError):
    """A solver's answer failed its check (status, feasibility or dual bound)."""


class LpBuilder:
    """Columns and rows in blocks; ``build`` gives a :class:`LinearProgram` to maximize."""

    def __init__(self) -> None:
        self.n_col = 0
        self.n_row = 0
        self._col_lo: list[FloatArray] = []
        self._col_hi: list[FloatArray] = []
        self._entries: list[tuple[IntArray, IntArray, FloatArray]] = []
        self._row_lo: list[FloatArray] = []
        self._row_hi: list[FloatArray] = []
        self._cost: dict[int, float] = {}

    def var(self, shape: tuple[int, ...], lo: ArrayLike = 0.0, hi: ArrayLike = 1.0) -> IntArray:
        """A block of columns with finite bounds; returns their indices, ``shape``."""
        n = int(np.prod(shape, dtype=np.int64))
        lo_a = np.broadcast_to(np.asarray(lo, dtype=np.float64), shape).ravel()
        hi_a = np.broadcast_to(np.asarray(hi, dtype=np.float64), shape).ravel()
        if not (np.all(np.isfinite(lo_a)) and np.all(np.isfinite(hi_a))):
            raise ValueError("every column needs finite bounds (the dual bound relies on it)")
        if np.any(lo_a > hi_a):
            raise ValueError("a column's lower bound exceeds its upper bound")
        idx = np.arange(self.n_col, self.n_col + n, dtype=np.int64).reshape(shape)
        self._col_lo.append(lo_a.copy())
        self._col_hi.append(hi_a.copy())
        self.n_col += n
        return idx

    def rows(
        self,
        shape: tuple[int, ...],
        terms: list[tuple[ArrayLike, ArrayLike]],
        lo: ArrayLike = -np.inf,
        hi: ArrayLike = np.inf,
    ) -> IntArray:
        """A block of rows lo <= sum of terms <= hi, one row per index of ``shape``.

        Each term is (columns, coefficients). The columns' leading axes broadcast to ``shape``;
        trailing axes beyond it are summed into the same row. Coefficients broadcast to the
        columns. Zero coefficients are kept, so they can be changed later.
        """
        n = int(np.prod(shape, dtype=np.int64))
        rid = np.arange(self.n_row, self.n_row + n, dtype=np.int64).reshape(shape)
        for cols, coef in terms:
            cols = np.asarray(cols, dtype=np.int64)
            lead = cols.shape[: len(shape)] if cols.ndim >= len(shape) else cols.shape
            pad = (1,) * (len(shape) - len(lead))
            cols = cols.reshape(pad + cols.shape) if pad else cols
            full = shape + cols.shape[len(shape) :]
            cols = np.broadcast_to(cols, full)
            r = np.broadcast_to(rid.reshape(shape + (1,) * (len(full) - len(shape))), full)
            v = np.broadcast_to(np.asarray(coef, dtype=np.float64), full)
            self._entries.append((r.ravel(), cols.ravel(), v.ravel()))
        self._row_lo.append(np.broadcast_to(np.asarray(lo, dtype=np.float64), shape).ravel())
        self._row_hi.append(np.broadcast_to(np.asarray(hi, dtype=np.float64), shape).ravel())
        self.n_row += n
        return rid

    def maximize(self, cols: ArrayLike, coef: ArrayLike = 1.0) -> None:
        """Add coef x cols to the objective."""
        c = np.asarray(cols, dtype=np.int64).ravel()
        v = np.broadcast_to(np.asarray(coef, dtype=np.float64), np.shape(cols)).ravel()
        for j, w in zip(c.tolist(), v.tolist(), strict=True):
            self._cost[j] = self._cost.get(j, 0.0) + w

    def build(self) -> LinearProgram:
        r = np.concatenate([e[0] for e in self._entries]) if self._entries else np.zeros(0, int)
        c = np.concatenate([e[1] for e in self._entries]) if self._entries else np.zeros(0, int)
        v = np.concatenate([e[2] for e in self._entries]) if self._entries else np.zeros(0)
        a = sp.csc_array((v, (r, c)), shape=(self.n_row, self.n_col))
        a.sum_duplicates()
        cost = np.zeros(self.n_col)
        for j, w in self._cost.items():
            cost[j] = w
        return LinearProgram(
            cost,
            a,
            np.concatenate(self._row_lo) if self._row_lo else np.zeros(0),
            np.concatenate(self._row_hi) if self._row_hi else np.zeros(0),
            np.concatenate(self._col_lo) if self._col_lo else np.zeros(0),
            np.concatenate(self._col_hi) if self._col_hi else np.zeros(0),
        )


@dataclass(frozen=True, slots=True)
class LpSolution:
    """One verified solve. ``dual_bound`` is the proven upper bound on the maximum (from the
    duals, over the column box); ``objective`` is that of ``x``, feasible within
    ``primal_violation`` (relative)."""

    status: str
    objective: float
    dual_bound: float
    x: FloatArray
    row_dual: FloatArray
    primal_violation: float


class LinearProgram:
    """maximize c @ x s.t. row_lo <= A x <= row_hi, col_lo <= x <= col_hi, kept in HiGHS.

    Row bounds and existing coefficients can be changed between solves; HiGHS then starts
    from the last basis.
    """

    def __init__(
        self,
        cost: FloatArray,
        a: sp.csc_array,
        row_lo: FloatArray,
        row_hi: FloatArray,
        col_lo: FloatArray,
        col_hi: FloatArray,
    ) -> None:
        self.cost, self.a = cost, sp.csc_array(a)
        self.row_lo, self.row_hi = row_lo.copy(), row_hi.copy()
        self.col_lo, self.col_hi = col_lo.copy(), col_hi.copy()
        self.solves = 0
        self.time_limit_s = np.inf  # HiGHS's wall-clock limit per solve (a planner's budget)
        finite = np.concatenate([row_lo, row_hi, col_lo, col_hi])
        self.scale = float(max(1.0, np.abs(finite[np.isfinite(finite)]).max(initial=1.0)))
        h = highs_model(cost, self.a, (self.row_lo, self.row_hi), (col_lo, col_hi))
        self._h = h

    @property
    def shape(self) -> tuple[int, int]:
        return self.a.shape

    def set_row_bounds(self, rows: IntArray, lo: ArrayLike, hi: ArrayLike) -> None:
        rows = np.asarray(rows, dtype=np.int64)
        lo_a = np.broadcast_to(np.asarray(lo, dtype=np.float64), rows.shape).ravel()
        hi_a = np.broadcast_to(np.asarray(hi, dtype=np.float64), rows.shape).ravel()
        rows = rows.ravel()
        self.row_lo[rows], self.row_hi[rows] = lo_a, hi_a
        # highspy has changeRowsBounds; its stubs list only the column version
        self._h.changeRowsBounds(rows.size, rows.astype(np.int32), lo_a, hi_a)  # type: ignore[attr-defined]

    def set_coefficients(self, rows: IntArray, cols: IntArray, values: ArrayLike) -> None:
        """Change entries that exist in A (kept at build even when zero)."""
        rows, cols = np.broadcast_arrays(np.asarray(rows, np.int64), np.asarray(cols, np.int64))
        vals = np.broadcast_to(np.asarray(values, dtype=np.float64), rows.shape).ravel()
        rows, cols = rows.ravel(), cols.ravel()
        a = self.a
        for r, c, v in zip(rows.tolist(), cols.tolist(), vals.tolist(), strict=True):
            lo, hi = a.indptr[c], a.indptr[c + 1]
            pos = lo + np.searchsorted(a.indices[lo:hi], r)
            if pos >= hi or a.indices[pos] != r:
                raise ValueError(f"coefficient ({r}, {c}) is not an entry of the matrix")
            a.data[pos] = v
            self._h.changeCoeff(int(r), int(c), float(v))

    def set_col_bounds(self, cols: IntArray, lo: ArrayLike, hi: ArrayLike) -> None:
        """Change column bounds (kept finite: the dual bound relies on it)."""
        cols = np.asarray(cols, dtype=np.int64).ravel()
        lo_a = np.broadcast_to(np.asarray(lo, dtype=np.float64), cols.shape).copy()
        hi_a = np.broadcast_to(np.asarray(hi, dtype=np.float64), cols.shape).copy()
        if not (np.all(np.isfinite(lo_a)) and np.all(np.isfinite(hi_a))) or np.any(lo_a > hi_a):
            raise ValueError("column bounds must be finite with lo <= hi")
        self.col_lo[cols], self.col_hi[cols] = lo_a, hi_a
        self._h.changeColsBounds(cols.size, cols.astype(np.int32), lo_a, hi_a)

    def set_cost(self, cols: IntArray, values: ArrayLike) -> None:
        """Replace the objective coefficients of ``cols`` (a planner's own objective)."""
        cols = np.asarray(cols, dtype=np.int64).ravel()
        vals = np.broadcast_to(np.asarray(values, dtype=np.float64), cols.shape).copy()
        self.cost[cols] = vals
        self._h.changeColsCost(cols.size, cols.astype(np.int32), vals)

    def solve(self, far: bool = False) -> LpSolution:
        """Solve; verify the status, the point's feasibility and the duals' bound.

        A warm solve restarts the dual simplex from the last basis: quick when a few bounds or
        coefficients moved. The first solve is cold, and so is one of a large model when the
        caller says the optimum moved ``far``: the basis is dropped and the interior-point
        method with crossover runs, much faster from scratch there. A warm solve that fails
        its check is repeated cold, a cold interior-point one by the simplex method; a cold
        simplex solve that fails raises :class:`LpVerificationError`.
        """
        big = self.a.shape[1] >= IPM_MIN_COLS
        cold = self.solves == 0 or (far and big)
        if not cold:
            try:
                return self._run(False, ipm=False)
            except LpVerificationError:
                pass  # repeated cold
        try:
            return self._run(True, ipm=big)
        except LpVerificationError:
            if not big:
                raise
        # HiGHS's interior point can end in 'Solve error' on a badly scaled model that
        # the simplex method solves: the slower method before giving up, after any cold IPM.
        return self._run(True, ipm=False)

    def _run(self, cold: bool, ipm: bool) -> LpSolution:
        h = self._h
        if cold:
            h.clearSolver()
        h.setOptionValue("solver", "ipm" if ipm else "simplex")
        h.setOptionValue("time_limit", float(self.time_limit_s))
        run_highs(h)
        self.solves += 1
        status = h.modelStatusToString(h.getModelStatus())
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            raise LpVerificationError(f"HiGHS ended with status {status!r}, not optimal")
        sol = h.getSolution()
        x = np.asarray(sol.col_value, dtype=np.float64)
        y = np.asarray(sol.row_dual, dtype=np.float64)
        objective = float(self.cost @ x)
        violation = self.primal_violation(x)
        if violation > FEAS_TOL:
            raise LpVerificationError(f"HiGHS's point violates a constraint by {violation:.3g}")
        bound = self.dual_bound(y)
        tol = FEAS_TOL * self.scale
        if not objective - tol <= bound <= objective + tol:
            raise LpVerificationError(
                f"the duals bound the maximum by {bound:.12g}, the point reaches "
                f"{objective:.12g}: they do not prove it optimal"
            )
        return LpSolution(status, objective, bound, x, y, violation)

    def primal_violation(self, x: FloatArray) -> float:
        """Largest bound violation of rows and columns, relative to each row's magnitude."""
        ax = self.a @ x
        scale = np.maximum(1.0, abs(self.a) @ np.abs(x))
        rows = np.maximum(self.row_lo - ax, ax - self.row_hi) / scale
        cols = np.maximum(self.col_lo - x, x - self.col_hi) / np.maximum(1.0, np.abs(x))
        return float(max(rows.max(initial=0.0), cols.max(initial=0.0), 0.0))

    def dual_bound(self, y: FloatArray) -> float:
        """max c @ x <= max over the box of (c - A^T y) @ x + max over the row range of y @ s.

        Weak duality for any y: c @ x = (c - A^T y) @ x + y @ (A x). A multiplier whose sign
        calls for an infinite row bound is zeroed first (it cannot help the bound).
        """
        y = np.where((y > 0) & ~np.isfinite(self.row_hi), 0.0, y)
        y = np.where((y < 0) & ~np.isfinite(self.row_lo), 0.0, y)
        d = self.cost - self.a.T @ y
        rows = np.where(y > 0, y * np.where(y > 0, self.row_hi, 0.0), 0.0)
        rows += np.where(y < 0, y * np.where(y < 0, self.row_lo, 0.0), 0.0)
        cols = np.where(d > 0, d * self.col_hi, d * self.col_lo)
        return float(rows.sum() + cols.sum())
