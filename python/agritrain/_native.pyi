"""Type hints of agritrain's native module (Rust, PyO3). Use the functions of
``agritrain`` itself; these are what they stand on."""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

__version__: str

_Path = Union[str, PathLike[str]]
_Outcome = Tuple[Optional[List[float]], Optional[str], float]

class ScenarioError(ValueError):
    """A scenario, a key or a value that is wrong: the message is the command line's."""

class RunError(RuntimeError):
    """A run, a sweep or an analysis that failed: the message is the command line's."""

class Interrupted(RuntimeError):
    """A job stopped by cancel() (Ctrl-C in Python)."""

class Scenario:
    """A checked scenario."""

    @staticmethod
    def load(path: _Path) -> "Scenario":
        """Read and check a scenario file (TOML)."""
    @staticmethod
    def from_toml(text: str, path: Optional[_Path] = None) -> "Scenario":
        """Check a scenario given as TOML text; ``path`` names it in errors and is where
        its relative files (a grid) are found."""
    def set(self, key: str, value: float) -> None:
        """Set the number at ``key`` (the keys of sweep files: ``unit.hopper.mass``,
        ``start.speed``) and check the scenario again."""
    @property
    def text(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def duration(self) -> float: ...
    @property
    def units(self) -> List[str]: ...
    @property
    def coupling(self) -> str: ...

class Job:
    """A run, a sweep or an analysis going in a thread of its own."""

    total: float
    unit: str
    def wait(self, timeout: float) -> bool: ...
    def progress(self) -> float: ...
    def cancel(self) -> None: ...
    def cancelled(self) -> bool: ...
    def result(self) -> Dict[str, Any]: ...

class SweepPlan:
    """A sweep expanded and checked, before any run."""

    def __init__(
        self,
        file: Optional[_Path] = None,
        base: Optional[Scenario] = None,
        vary: Sequence[Tuple[str, Sequence[float]]] = ...,
        combine: str = "grid",
        name: Optional[str] = None,
    ) -> None: ...
    def __len__(self) -> int: ...
    def cases(self) -> List[bytes]:
        """Each run as bytes for ``agritrain.run_case``."""
    @property
    def keys(self) -> List[str]: ...
    @property
    def name(self) -> str: ...

def start_run(
    scenario: Scenario,
    mode: str,
    out: Optional[_Path] = None,
    force: bool = False,
    figures: bool = False,
    bin_dir: Optional[_Path] = None,
) -> Job: ...
def start_sweep(
    plan: SweepPlan,
    out: Optional[_Path] = None,
    jobs: Optional[int] = None,
    keep_runs: bool = False,
) -> Job: ...
def sweep_case(case: bytes) -> _Outcome: ...
def sweep_merge(
    plan: SweepPlan, outcomes: Sequence[_Outcome], seconds: float, out: Optional[_Path] = None
) -> Dict[str, Any]: ...
def start_modes(
    scenario: Scenario,
    speeds: Optional[Sequence[float]] = None,
    about: str = "straight",
    tolerance: float = ...,
    out: Optional[_Path] = None,
    force: bool = False,
    figures: bool = False,
) -> Job: ...
