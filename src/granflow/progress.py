"""The one progress bar (rich, on stderr) for long work: simulated time, frames, repeats,
sweep points."""

from __future__ import annotations

import contextlib
import sys


@contextlib.contextmanager
def progress_bar(description: str, unit: str = "", enabled: bool = True, transient: bool = False):
    """Yield ``update(done, total)``; draws a rich bar with ETA on stderr when enabled.

    ``transient``: the bar is removed from the terminal when the work ends.
    """
    if not enabled:
        yield lambda done, total: None
        return
    from rich.console import Console
    from rich.progress import (BarColumn, Progress, TaskProgressColumn, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    console = Console(file=sys.stderr)
    cols = [TextColumn("[bold]{task.description}"), BarColumn(), TaskProgressColumn(),
            TextColumn("{task.completed:.3g}/{task.total:.3g} " + unit), TimeElapsedColumn(),
            TextColumn("ETA"), TimeRemainingColumn()]
    with Progress(*cols, console=console, transient=transient) as prog:
        task = prog.add_task(description, total=1.0)

        def update(done: float, total: float) -> None:
            prog.update(task, completed=done, total=total)

        yield update
