"""See a run: its trips rebuilt exactly, scenes at any instant, SoC strips.

The pictures are in their own modules, so that importing this package stays light:
:mod:`uavcharge.view.page` (the HTML viewer), :mod:`uavcharge.view.plots` (matplotlib) and
:mod:`uavcharge.view.animation` (GIF / MP4); :mod:`uavcharge.plot` gathers them for notebooks.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import lazy_loader

if TYPE_CHECKING:
    from uavcharge.view.motion import ACTIVITIES, Scene, Trips, frame_times, scene, settled_s, trips
    from uavcharge.view.strips import Strips, strips
    from uavcharge.view.track import RunTrack, ViewError

__all__ = [
    "ACTIVITIES",
    "RunTrack",
    "Scene",
    "Strips",
    "Trips",
    "ViewError",
    "frame_times",
    "scene",
    "settled_s",
    "strips",
    "trips",
]

# Imported on first use: the tracks bring pandas, which `uavcharge --help` does not need.
__getattr__, __dir__, _ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "motion": ["ACTIVITIES", "Scene", "Trips", "frame_times", "scene", "settled_s", "trips"],
        "strips": ["Strips", "strips"],
        "track": ["RunTrack", "ViewError"],
    },
)
