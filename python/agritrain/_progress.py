"""The progress bar of a job: tqdm's (a widget in notebooks, a line in terminals), and
nothing where there is no one to see it."""

from __future__ import annotations

import sys
from typing import Any, Optional

#: How often a waiting job is looked at [s]: the bar's refresh, and how soon Ctrl-C
#: is noticed.
POLL = 0.1


class Bar:
    """A bar for a job of ``total`` in ``unit`` ("s" of simulated time, "runs")."""

    def __init__(self, total: float, unit: str, desc: str, show: bool) -> None:
        self._bar: Optional[Any] = None
        self._unit = unit
        if not show:
            return
        try:
            from tqdm.auto import tqdm
        except ImportError:  # tqdm is a dependency; a broken install only loses the bar
            return
        fmt = None
        if unit == "s":
            fmt = "{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]"
        self._bar = tqdm(
            total=(total if unit == "s" else int(total)) if total > 0 else None,
            desc=desc,
            unit=unit,
            bar_format=fmt,
            file=sys.stderr,
            leave=True,
        )

    def update(self, value: float) -> None:
        if self._bar is None:
            return
        value = min(value, self._bar.total or value)
        if self._unit != "s":
            value = int(value)
        if value != self._bar.n:  # a line per change where the bar cannot redraw in place
            self._bar.n = value
            self._bar.refresh()

    def close(self, value: Optional[float] = None) -> None:
        if self._bar is not None:
            if value is not None:
                self.update(value)
            self._bar.close()
            self._bar = None


def wait(job: Any, desc: str, progress: bool) -> Any:
    """Wait for ``job`` (without the GIL) while drawing its bar; Ctrl-C cancels it, waits
    for it to stop cleanly (its files finished) and raises KeyboardInterrupt."""
    bar = Bar(job.total, job.unit, desc, progress)
    try:
        while not job.wait(POLL):
            bar.update(job.progress())
        bar.close(job.progress())
    except KeyboardInterrupt:
        job.cancel()
        bar.close()
        # A run stops at its next row and a sweep after the runs going: a few seconds
        # at most. A second Ctrl-C leaves it to finish in the background.
        job.wait(60.0)
        raise
    finally:
        bar.close()
    return job.result()
