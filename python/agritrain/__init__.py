"""agritrain: multi-unit agricultural trains (tractor → hopper → seeder) as spatial rigid
bodies on elastic tyres, from Python.

The runs are agritrain's own (the Rust run library, the same engines and files as the
``coordinator`` command line), going in a thread of their own without the GIL::

    import agritrain
    s = agritrain.Scenario.load("scenarios/harmonic-steer.toml")
    s.set("unit.hopper.mass", 15000.0)
    r = agritrain.run(s)                       # or mode="distributed", out="runs/mine"
    r.columns["hopper.vy"], r.summary["units"][1]["vy"]["peak_to_peak"]

    sweep = agritrain.sweep(s, {"unit.hopper.mass": [4536.0, 15604.0]})
    sweep.to_pandas()

Errors are :class:`ScenarioError` (bad input) and :class:`RunError` (a run that
failed), with the command line's messages. Ctrl-C stops a run cleanly (its files
finished) and raises KeyboardInterrupt.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native, _progress, _tables
from ._native import Interrupted, RunError, Scenario, ScenarioError, SweepPlan

__version__ = _native.__version__

__all__ = [
    "Scenario",
    "ScenarioError",
    "RunError",
    "Interrupted",
    "Result",
    "SweepResult",
    "ModesResult",
    "SweepPlan",
    "run",
    "sweep",
    "sweep_plan",
    "run_case",
    "sweep_merge",
    "modes",
]

PathLike = Union[str, "os.PathLike[str]"]
ScenarioLike = Union[Scenario, PathLike]


def _scenario(s: ScenarioLike) -> Scenario:
    if isinstance(s, Scenario):
        return s
    if isinstance(s, (str, os.PathLike)):
        return Scenario.load(os.fspath(s))
    raise TypeError(f"a scenario is an agritrain.Scenario or a path, not {type(s).__name__}")


def _path(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


class Result:
    """A finished run: its rows by column, its summary and its folder."""

    def __init__(self, raw: Dict[str, Any]) -> None:
        #: Each CSV column by name, as a float64 array: the numbers of timeseries.csv.
        self.columns: Dict[str, np.ndarray] = {
            name: np.frombuffer(b, dtype="<f8") for name, b in raw["columns"].items()
        }
        #: summary.json as a dict.
        self.summary: Dict[str, Any] = json.loads(raw["summary"])
        #: The run folder, or None when the run wrote to a folder of its own (removed).
        self.folder: Optional[Path] = None if raw["folder"] is None else Path(raw["folder"])
        #: Integrator steps taken.
        self.steps: int = raw["steps"]
        #: Wall time of the run [s].
        self.wall_seconds: float = raw["wall"]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def t(self) -> np.ndarray:
        """The output instants [s]."""
        return self.columns["time"]

    def to_pandas(self):
        """The rows as a pandas DataFrame (pandas must be installed)."""
        return _tables.to_pandas(self.columns)

    def __repr__(self) -> str:
        where = f", folder={str(self.folder)!r}" if self.folder else ""
        return f"Result({len(self.t)} rows, {len(self.columns)} columns{where})"


class _Table:
    """A table the command line writes (sweep.csv, modes.csv), read into columns."""

    def __init__(self, csv: str, folder: Optional[str]) -> None:
        #: The CSV text, exactly as written.
        self.csv: str = csv
        #: Each column by name: a float array for numbers (empty fields NaN), else strings.
        self.columns: Dict[str, _tables.Column] = _tables.columns(csv)
        #: The folder written, or None.
        self.folder: Optional[Path] = None if folder is None else Path(folder)

    def __getitem__(self, name: str) -> _tables.Column:
        return self.columns[name]

    def __len__(self) -> int:
        first = next(iter(self.columns.values()), [])
        return len(first)

    def to_pandas(self):
        """The table as a pandas DataFrame (pandas must be installed)."""
        return _tables.to_pandas(self.columns)


class SweepResult(_Table):
    """A finished sweep: sweep.csv by column (``run``, the varied keys, ``status``, the
    merits, ``wall_seconds``) and its folder."""

    def __repr__(self) -> str:
        return f"SweepResult({len(self)} runs, {len(self.columns)} columns)"


class ModesResult(_Table):
    """A finished modes analysis: modes.csv by column, and critical_speeds.json."""

    def __init__(self, raw: Dict[str, Any]) -> None:
        super().__init__(raw["csv"], raw["folder"])
        #: critical_speeds.json as a dict.
        self.critical: Dict[str, Any] = json.loads(raw["critical"])

    def __repr__(self) -> str:
        return f"ModesResult({len(self)} modes)"


def _bin_dir(bin_dir: Optional[PathLike]) -> Optional[str]:
    """Where the node binaries are: as given, AGRITRAIN_BIN_DIR, or beside tractor-node
    on PATH."""
    if bin_dir is not None:
        return os.fspath(bin_dir)
    if os.environ.get("AGRITRAIN_BIN_DIR"):
        return os.environ["AGRITRAIN_BIN_DIR"]
    found = shutil.which("tractor-node")
    return None if found is None else str(Path(found).resolve().parent)


def run(
    scenario: ScenarioLike,
    mode: str = "in-process",
    out: Optional[PathLike] = None,
    *,
    force: bool = False,
    figures: bool = False,
    bin_dir: Optional[PathLike] = None,
    progress: bool = True,
) -> Result:
    """Run a scenario as ``coordinator run`` does and return its :class:`Result`.

    ``mode`` is ``"in-process"`` (the whole train in this process) or
    ``"distributed"`` (one node process per unit over zenoh; the node binaries are
    found in ``bin_dir``, ``$AGRITRAIN_BIN_DIR`` or on PATH). With ``out`` the run's
    files go there (``force`` replaces a run it holds; ``figures`` adds the PNGs), else
    into a folder of its own that is removed. The GIL is released while the run goes;
    Ctrl-C stops it cleanly and raises KeyboardInterrupt.
    """
    s = _scenario(scenario)
    job = _native.start_run(
        s, mode, _path(out), force, figures, _bin_dir(bin_dir) if mode == "distributed" else None
    )
    return Result(_progress.wait(job, s.name, progress))


def sweep_plan(
    base: ScenarioLike,
    vary: Optional[Mapping[str, Iterable[float]]] = None,
    *,
    combine: str = "grid",
    name: Optional[str] = None,
) -> SweepPlan:
    """A sweep expanded and checked before anything runs: a sweep file (``base`` a
    sweep file's path, no ``vary``), or a base scenario with ``vary`` mapping each key
    (``unit.hopper.mass``) to its values, combined ``"grid"`` or ``"zip"``."""
    if vary is None:
        if not isinstance(base, (str, os.PathLike)):
            raise TypeError("without vary, base is the path of a sweep file")
        return SweepPlan(file=os.fspath(base))
    pairs: List[Tuple[str, List[float]]] = []
    for key, values in vary.items():
        values = list(np.atleast_1d(np.asarray(values, dtype=float)))
        pairs.append((key, [float(v) for v in values]))
    return SweepPlan(base=_scenario(base), vary=pairs, combine=combine, name=name)


def run_case(case: Tuple[str, str, str]) -> Tuple[Optional[List[float]], Optional[str], float]:
    """Run one case of a sweep (one of ``plan.cases()``: its scenario's text, path and
    name) on this machine: its merits (or None), its error (or None) and its wall time
    [s]. What a Dask worker runs."""
    text, path, name = case
    return _native.sweep_case(text, path, name)


def sweep_merge(
    plan: SweepPlan,
    outcomes: Sequence[Tuple[Optional[List[float]], Optional[str], float]],
    out: Optional[PathLike] = None,
    seconds: Optional[float] = None,
) -> SweepResult:
    """Write a sweep's sweep.toml, sweep.csv and figures into ``out`` from the outcomes
    of its cases (``run_case`` of each of ``plan.cases()``, in that order), wherever
    they ran; ``seconds`` is the sweep's wall time (for its runs per second)."""
    total = seconds if seconds is not None else max(sum(o[2] for o in outcomes), 1e-9)
    raw = _native.sweep_merge(plan, list(outcomes), float(total), _path(out))
    return SweepResult(raw["csv"], raw["folder"])


def sweep(
    base: ScenarioLike,
    vary: Optional[Mapping[str, Iterable[float]]] = None,
    *,
    combine: str = "grid",
    name: Optional[str] = None,
    jobs: Optional[int] = None,
    out: Optional[PathLike] = None,
    keep_runs: bool = False,
    client: Any = None,
    progress: bool = True,
) -> SweepResult:
    """Run a sweep as ``coordinator sweep`` does: the same runs, merits and sweep.csv.

    ``base`` and ``vary`` as for :func:`sweep_plan`. The runs go on this machine, ``jobs``
    at a time (one per core by default), or with ``client`` (a
    ``dask.distributed.Client``) on its cluster's workers, which need agritrain
    installed. With ``out`` the folder is kept (each run's files too with
    ``keep_runs``, on this machine only).
    """
    plan = sweep_plan(base, vary, combine=combine, name=name)
    if client is not None:
        from . import _dask

        if keep_runs:
            raise ScenarioError("keep_runs keeps the runs' files on this machine: not with client")
        return _dask.sweep(plan, client, _path(out), progress)
    job = _native.start_sweep(plan, _path(out), jobs, keep_runs)
    raw = _progress.wait(job, plan.name, progress)
    return SweepResult(raw["csv"], raw["folder"])


def modes(
    scenario: ScenarioLike,
    speeds: Optional[Iterable[float]] = None,
    *,
    about: str = "straight",
    tolerance: float = 1e-3,
    out: Optional[PathLike] = None,
    force: bool = False,
    figures: bool = False,
    progress: bool = True,
) -> ModesResult:
    """The modes of a scenario's train about its steady run at each speed, as
    ``coordinator modes`` finds them: modes.csv's rows and critical_speeds.json."""
    s = _scenario(scenario)
    sp = None if speeds is None else [float(v) for v in np.atleast_1d(np.asarray(speeds, dtype=float))]
    job = _native.start_modes(s, sp, about, float(tolerance), _path(out), force, figures)
    return ModesResult(_progress.wait(job, f"modes {s.name}", progress))
