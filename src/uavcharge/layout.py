"""Initial placement of towers, MBS drones and charging drones on the map."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["grid_positions", "place"]


def grid_positions(n: int, width_m: float, height_m: float) -> NDArray[np.float64]:
    """Centres of the first n cells of a near-square lattice covering the map, [n, 2].

    The lattice has ``cols x rows`` cells with cols/rows close to width/height, so that
    cells are close to square; cells are filled row by row from the bottom left.
    """
    cols = max(1, round(math.sqrt(n * width_m / height_m)))
    rows = math.ceil(n / cols)
    cols = math.ceil(n / rows)  # shrink columns again when rounding left spare cells
    k = np.arange(n)
    x = (k % cols + 0.5) * width_m / cols
    y = (k // cols + 0.5) * height_m / rows
    return np.column_stack([x, y])


def place(
    n: int,
    how: str,
    width_m: float,
    height_m: float,
    altitude_m: float,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """[n, 3] positions: on the grid or uniform on the map, at ``altitude_m``."""
    if how == "grid":
        xy = grid_positions(n, width_m, height_m)
    elif how == "uniform":
        xy = rng.uniform((0.0, 0.0), (width_m, height_m), size=(n, 2))
    else:
        raise ValueError(f"placement {how!r} is not one of ['grid', 'uniform']")
    return np.column_stack([xy, np.full(n, altitude_m)])
