"""ridelab: vehicle suspension simulation and controller design, from Python.

The package wraps the ridelab Rust library itself (not the command-line tool): the same
scenario schema, validation and located errors, the same models and metrics, the same
batch engine.

    >>> import ridelab
    >>> s = ridelab.Scenario.from_file("studies/model-comparison/quarter-bump-hole.toml",
    ...                                overrides={"vehicle.body.mass": 350.0})
    >>> r = s.run()
    >>> r["body.heave_acc"]            # NumPy array, m/s^2
    >>> r.metrics["body.heave_acc.wk_rms"], r.run_info["real_time_factor"]
    >>> s.linear().A                   # state matrix about static equilibrium
    >>> ridelab.batch("studies/montecarlo/quarter-class-c.toml").to_pandas()
    >>> ridelab.montecarlo("studies/montecarlo/quarter-class-c.toml", backend="ray")

Bad input raises ridelab.ScenarioError (attributes file, path, allowed); a run that
cannot be completed raises ridelab.SimulationError. Units are SI throughout.
"""

from ._ridelab import (  # noqa: F401
    BatchResult,
    BatchSession,
    CompareResult,
    Error,
    LinearModel,
    RunResult,
    Scenario,
    ScenarioError,
    SimulationError,
    SweepResult,
    __version__,
    OptimizeResult,
    compare,
    run_chunk,
    run_chunk_at,
    sweep,
)
from ._batch import MonteCarloResult, batch, montecarlo, optimize  # noqa: F401
from . import design, ts  # noqa: F401

__all__ = [
    "BatchResult",
    "BatchSession",
    "MonteCarloResult",
    "CompareResult",
    "Error",
    "LinearModel",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "SweepResult",
    "__version__",
    "batch",
    "compare",
    "design",
    "montecarlo",
    "optimize",
    "OptimizeResult",
    "run_chunk",
    "run_chunk_at",
    "sweep",
    "ts",
]
