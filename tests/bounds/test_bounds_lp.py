"""The LP layer: block assembly, HiGHS answers checked, the dual bound valid for any duals."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavcharge.bounds.lp import LpBuilder, LpVerificationError


def _small() -> tuple[LpBuilder, np.ndarray]:
    """max x0 + x1 + x2 s.t. x0 + 2 x1 <= 4, x0 - x1 >= 1, x1 + x2 <= 1.5, x in [0, 10]."""
    b = LpBuilder()
    x = b.var((3,), 0.0, 10.0)
    b.rows((1,), [(x[None, :2], np.array([1.0, 2.0]))], hi=4.0)
    b.rows((1,), [(x[None, :2], np.array([1.0, -1.0]))], lo=1.0)
    b.rows((1,), [(x[None, 1:], 1.0)], hi=1.5)
    b.maximize(x)
    return b, x


def test_optimum_by_hand_and_the_duals_prove_it() -> None:
    b, _ = _small()
    lp = b.build()
    sol = lp.solve()
    # x1 = 0 (it costs two units of row 0 for one of objective); x0 = 4, x2 = 1.5
    assert sol.x == pytest.approx([4.0, 0.0, 1.5])
    assert sol.objective == pytest.approx(5.5)
    assert sol.dual_bound == pytest.approx(5.5, abs=1e-9)
    assert sol.primal_violation < 1e-12


@settings(max_examples=50, deadline=None)
@given(y=st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3))
def test_any_multipliers_bound_the_maximum(y: list[float]) -> None:
    """Weak duality over the box: every y gives a bound at least the optimum."""
    lp = _small()[0].build()
    assert lp.dual_bound(np.asarray(y)) >= 5.5 - 1e-9


def test_rows_sum_trailing_axes_and_broadcast_leading_ones() -> None:
    b = LpBuilder()
    x = b.var((2, 3), 0.0, 1.0)
    w = b.var((2,), 0.0, 1.0)
    rows = b.rows((2,), [(x, np.array([1.0, 2.0, 3.0])), (w, -1.0)], hi=0.0)
    lp = b.build()
    dense = lp.a.toarray()
    assert rows.tolist() == [0, 1]
    assert dense[0].tolist() == [1, 2, 3, 0, 0, 0, -1, 0]
    assert dense[1].tolist() == [0, 0, 0, 1, 2, 3, 0, -1]


def test_changed_bounds_and_coefficients_are_solved_again() -> None:
    b = LpBuilder()
    x = b.var((2,), 0.0, 10.0)
    r = b.rows((1,), [(x[None], np.array([1.0, 0.0]))], hi=3.0)  # x0 <= 3, x1 free of it
    b.rows((1,), [(x[None], 1.0)], hi=5.0)
    b.maximize(x[0])
    lp = b.build()
    assert lp.solve().objective == pytest.approx(3.0)
    lp.set_row_bounds(r, -np.inf, 4.0)
    assert lp.solve().objective == pytest.approx(4.0)
    lp.set_coefficients(r, x[1:2], 1.0)  # x0 + x1 <= 4, x0 + x1 <= 5
    assert lp.solve().objective == pytest.approx(4.0)
    lp.set_coefficients(r, x[:1], 2.0)  # 2 x0 + x1 <= 4
    assert lp.solve().objective == pytest.approx(2.0)
    lp.set_cost(x, [0.0, 1.0])  # now maximize x1: 4 (row r with x0 = 0)
    sol = lp.solve()
    assert sol.objective == pytest.approx(4.0) and sol.dual_bound == pytest.approx(4.0)
    with pytest.raises(ValueError, match="not an entry"):
        lp.set_coefficients(r + 5, x[:1], 1.0)  # no such row


def test_infeasible_and_unbounded_columns_are_refused() -> None:
    b = LpBuilder()
    x = b.var((1,), 0.0, 1.0)
    b.rows((1,), [(x, 1.0)], lo=2.0)  # x >= 2 with x <= 1
    b.maximize(x)
    with pytest.raises(LpVerificationError, match="not optimal"):
        b.build().solve()
    with pytest.raises(ValueError, match="finite bounds"):
        LpBuilder().var((2,), 0.0, np.inf)


def test_a_failed_interior_point_solve_is_repeated_by_simplex(monkeypatch) -> None:
    """HiGHS's IPM can end in 'Solve error' where the simplex method solves the model."""
    import uavcharge.bounds.lp as lp_mod

    monkeypatch.setattr(lp_mod, "IPM_MIN_COLS", 1)  # the small model counts as large
    b, _ = _small()
    lp = b.build()
    real_run = lp._run
    methods: list[bool] = []

    def ipm_fails(cold: bool, ipm: bool) -> object:
        methods.append(ipm)
        if ipm:
            raise LpVerificationError("HiGHS ended with status 'Solve error', not optimal")
        return real_run(cold, ipm)

    monkeypatch.setattr(lp, "_run", ipm_fails)
    sol = lp.solve()
    assert methods == [True, False]
    assert sol.objective == pytest.approx(5.5)
    assert sol.x == pytest.approx([4.0, 0.0, 1.5])


def test_a_failed_warm_solve_is_repeated_cold_down_to_simplex(monkeypatch) -> None:
    """Warm simplex, then cold interior point, then cold simplex: each failure steps down."""
    import uavcharge.bounds.lp as lp_mod

    monkeypatch.setattr(lp_mod, "IPM_MIN_COLS", 1)
    b, _ = _small()
    lp = b.build()
    lp.solve()  # the first solve is cold; the next one warm
    real_run = lp._run
    calls: list[tuple[bool, bool]] = []

    def only_cold_simplex(cold: bool, ipm: bool) -> object:
        calls.append((cold, ipm))
        if not cold or ipm:
            raise LpVerificationError("HiGHS ended with status 'Solve error', not optimal")
        return real_run(cold, ipm)

    monkeypatch.setattr(lp, "_run", only_cold_simplex)
    assert lp.solve().objective == pytest.approx(5.5)
    assert calls == [(False, False), (True, True), (True, False)]
