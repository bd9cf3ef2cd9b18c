"""Type stubs of the native module (see the docstrings of each item)."""

from os import PathLike
from typing import Any, Dict, List, Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Error(Exception): ...

class ScenarioError(Error):
    """Bad input; the message names the file, the key path and what is allowed."""

    file: Optional[str]
    path: Optional[str]
    allowed: List[str]

class SimulationError(Error):
    """A run could not be completed (diverged, integrator or linear-algebra failure)."""

    file: Optional[str]
    path: Optional[str]
    allowed: List[str]

_Path = Union[str, "PathLike[str]"]
_Value = Union[bool, int, float, str, List[Any], Dict[str, Any]]

class Scenario:
    """A validated scenario (docs/scenarios.md)."""

    @staticmethod
    def from_file(path: _Path, overrides: Optional[Dict[str, _Value]] = None) -> "Scenario": ...
    @staticmethod
    def from_dict(
        d: Dict[str, Any],
        base_dir: Optional[_Path] = None,
        name: str = "scenario",
        overrides: Optional[Dict[str, _Value]] = None,
    ) -> "Scenario": ...
    @property
    def name(self) -> str: ...
    @property
    def seed(self) -> int: ...
    def to_toml(self) -> str: ...
    def run(self) -> "RunResult":
        """Runs the scenario (GIL released) and returns its channels, metrics and statistics."""
    def linear(self) -> "LinearModel":
        """The model linearised about static equilibrium."""
    def freq(self, from_hz: float = 0.1, to_hz: float = 50.0, points: int = 200) -> Dict[str, Any]:
        """`ridelab freq`: {"f_hz", "outputs", <corner>: complex H (frequency x output)}."""

class RunResult:
    """One run: channels as NumPy arrays (SI units), metrics, solver statistics."""

    @property
    def t(self) -> npt.NDArray[np.float64]: ...
    @property
    def channels(self) -> List[str]: ...
    @property
    def units(self) -> Dict[str, str]: ...
    @property
    def descriptions(self) -> Dict[str, str]: ...
    @property
    def metrics(self) -> Dict[str, float]: ...
    @property
    def metric_units(self) -> Dict[str, str]: ...
    @property
    def run_info(self) -> Dict[str, Union[int, float]]: ...
    def __getitem__(self, name: str) -> npt.NDArray[np.float64]: ...
    def __contains__(self, name: str) -> bool: ...
    def __len__(self) -> int: ...
    def to_pandas(self) -> Any: ...
    def to_polars(self) -> Any: ...

class LinearModel:
    """x' = A x + B u, y = C x + D u about static equilibrium."""

    states: List[str]
    inputs: List[str]
    outputs: List[str]
    corners: List[str]
    @property
    def A(self) -> npt.NDArray[np.float64]: ...
    @property
    def B(self) -> npt.NDArray[np.float64]: ...
    @property
    def C(self) -> npt.NDArray[np.float64]: ...
    @property
    def D(self) -> npt.NDArray[np.float64]: ...
    @property
    def modes(self) -> List[Dict[str, Any]]: ...
    def road_response(self, f_hz: List[float], corner: str) -> npt.NDArray[np.complex128]:
        """H[i, o]: output o per metre of road under `corner` at f_hz[i] Hz."""
    def to_control(self) -> Any:
        """A python-control StateSpace with the state, input and output names."""

class BatchResult:
    """A finished batch, one row per run in run order."""

    @property
    def parameters(self) -> List[str]: ...
    @property
    def metrics(self) -> List[str]: ...
    @property
    def units(self) -> Dict[str, str]: ...
    @property
    def failed(self) -> int: ...
    @property
    def resumed(self) -> int: ...
    @property
    def real_time_factor(self) -> float: ...
    @property
    def complete(self) -> bool: ...
    def columns(self) -> Dict[str, Any]: ...
    def to_pandas(self) -> Any: ...
    def statistics(self) -> Dict[str, Dict[str, Any]]:
        """Monte Carlo statistics of every kept metric, as montecarlo.json."""
    def to_parquet(self, path: _Path) -> None:
        """Writes batch.parquet as `ridelab batch` does (same bytes), whole or not at all."""
    def to_csv(self, path: _Path) -> None:
        """Writes batch.csv as `ridelab batch` does (same bytes), whole or not at all."""
    def __len__(self) -> int: ...

def batch(path: _Path, journal: Optional[_Path] = None, threads: Optional[int] = None) -> BatchResult:
    """Runs a batch file on this machine's threads (ridelab.batch wraps it, with backends)."""

class BatchSession:
    """A batch collected on a driver from chunks run elsewhere (the Ray backend)."""

    def __init__(self, path: _Path, journal: Optional[_Path] = None) -> None: ...
    @property
    def payload(self) -> str: ...
    @property
    def total(self) -> int: ...
    @property
    def finished(self) -> int: ...
    @property
    def resumed(self) -> int: ...
    def pending(self) -> Any:
        """The runs without a row, in index order (uint64 array)."""
    def add(self, table: bytes) -> int:
        """Places a chunk's rows (run_chunk's bytes); returns how many were new."""
    def sync(self) -> None: ...
    def finish(self) -> BatchResult: ...

def run_chunk(payload: str, runs: List[int], threads: int = 1) -> bytes:
    """Runs some runs of a batch payload; their rows as an Arrow IPC stream."""

class SweepResult:
    """A finished sweep: results.csv as arrays, and every run's RunResult."""

    parameters: List[str]
    metrics: List[str]
    runs: List[RunResult]
    def columns(self) -> Dict[str, Any]: ...
    def to_pandas(self) -> Any: ...
    def __len__(self) -> int: ...

def sweep(path: _Path) -> SweepResult:
    """Runs a sweep file (grid or one-at-a-time) as `ridelab sweep` does."""

class CompareResult:
    """A finished comparison: comparison.csv as arrays, and every configuration's RunResult."""

    configs: List[str]
    baseline: str
    metrics: List[str]
    runs: List[RunResult]
    def columns(self) -> Dict[str, Any]: ...
    def to_pandas(self) -> Any: ...
    def __len__(self) -> int: ...

def compare(path: _Path) -> CompareResult:
    """Runs a comparison study as `ridelab compare` does."""

class LqrDesign:
    """An LQR design u = -K x with its verification."""

    states: List[str]
    inputs: List[str]
    K: Any
    P: Any
    Q: Any
    R: Any
    N: Any
    A: Any
    B: Any
    closed_loop_eigenvalues: List[complex]
    riccati_residual: float
    newton_kleinman_steps: int

def design_lqr(
    scenario: Scenario,
    outputs: Optional[Dict[str, float]] = None,
    states: Optional[Dict[str, float]] = None,
    input_weight: Optional[float] = None,
) -> LqrDesign:
    """The LQR design of a scenario's model (ridelab.design.lqr wraps it)."""

def run_chunk_at(payload: str, asks: List[Any], threads: int = 1) -> bytes:
    """Runs (evaluation, [values]) pairs of a batch payload; their rows as an Arrow IPC stream."""

class OptimizeResult:
    """A finished optimisation: best, baseline, front, evaluations, objectives."""

    best: Optional[Dict[str, Any]]
    baseline: Optional[Dict[str, Any]]
    front: List[Dict[str, Any]]
    objective_names: List[str]
    evaluations: BatchResult
    objectives: Any
    violation: Any
    termination: str
    generations: int
    def best_scenario(self) -> Optional[Scenario]:
        """The best design as a Scenario, ready to run()."""

def optimize(
    path: _Path, journal: Optional[_Path] = None, threads: Optional[int] = None, evaluate: Any = None
) -> OptimizeResult:
    """Runs an optimisation file (ridelab.optimize wraps it, with backends)."""

HAS_LMI: bool

class TsModel:
    """A Takagi-Sugeno model: premises, rules with vertex matrices."""

    states: List[str]
    inputs: List[str]
    disturbances: List[str]
    premises: List[Dict[str, Any]]
    rules: List[Dict[str, Any]]
    def to_json(self) -> Dict[str, Any]: ...

def ts_build(path: _Path, overrides: Optional[Dict[str, Any]] = None) -> TsModel: ...
def ts_validate(path: _Path, overrides: Optional[Dict[str, Any]] = None) -> Dict[str, Dict[str, Any]]: ...
def ts_synthesize(path: _Path, overrides: Optional[Dict[str, Any]] = None) -> Dict[str, Any]: ...
