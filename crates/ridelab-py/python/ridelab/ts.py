"""Takagi–Sugeno models of a study file (docs/takagi-sugeno.md): `build` gives the T-S
model (rules, premises, vertex matrices), `validate` runs it against the nonlinear model
on every test, `synthesize` designs a PDC controller by LMIs (needs a wheel built with
the `lmi` feature; `ridelab.ts.HAS_LMI` says whether this one was)."""

from __future__ import annotations

from typing import Any, Dict, Optional

from . import _ridelab
from ._ridelab import TsModel

__all__ = ["HAS_LMI", "TsModel", "build", "synthesize", "validate"]

HAS_LMI: bool = _ridelab.HAS_LMI


def build(path, overrides: Optional[Dict[str, Any]] = None) -> TsModel:
    """The T-S model of the study file at `path`, as `ridelab ts build` writes it
    (`to_json()` is ts_model.json). `overrides` are parameter paths of the file."""
    return _ridelab.ts_build(path, overrides)


def validate(path, overrides: Optional[Dict[str, Any]] = None) -> Dict[str, Dict[str, Any]]:
    """The nonlinear model against its T-S model on every test of the study file, as
    `ridelab ts validate` runs them: {case: {"t", "names", "nonlinear", "ts" (channel x
    sample arrays), "errors" (validation.json's), "premises", "sector_exits"}}."""
    return _ridelab.ts_validate(path, overrides)


def synthesize(path, overrides: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
    """The PDC design of a vehicle study's [synthesis] table by LMIs: status, gamma,
    gains (K_j in rule order), P, X. Raises ridelab.Error when this wheel was built
    without the `lmi` feature."""
    return _ridelab.ts_synthesize(path, overrides)
