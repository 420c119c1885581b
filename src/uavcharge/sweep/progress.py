"""A live progress bar of a sweep: done, failed and running runs, and the time remaining."""

from __future__ import annotations

from types import TracebackType

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

__all__ = ["SweepProgress"]


class SweepProgress:
    """One rich bar over the runs still to do (skipped runs are not counted, so the ETA holds)."""

    def __init__(self, total: int, *, enabled: bool = True, console: Console | None = None):
        self._progress = Progress(
            TextColumn("[bold]sweep"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("[green]{task.fields[done]} done[/] [red]{task.fields[failed]} failed[/]"),
            TextColumn("{task.fields[running]} running"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=console or Console(stderr=True),
            disable=not enabled,
        )
        self._task: TaskID = self._progress.add_task(
            "sweep", total=total, done=0, failed=0, running=0
        )

    def __enter__(self) -> SweepProgress:
        self._progress.start()
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._progress.stop()

    def update(self, *, done: int, failed: int, running: int) -> None:
        """Show the counts of this session's runs."""
        self._progress.update(
            self._task, completed=done + failed, done=done, failed=failed, running=running
        )
