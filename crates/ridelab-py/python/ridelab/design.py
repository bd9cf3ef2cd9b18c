"""Controller design on a scenario's model (docs/python.md)."""

from __future__ import annotations

from typing import Dict, Optional

from . import _ridelab
from ._ridelab import LqrDesign

__all__ = ["LqrDesign", "lqr"]


def lqr(
    scenario: "_ridelab.Scenario",
    outputs: Optional[Dict[str, float]] = None,
    states: Optional[Dict[str, float]] = None,
    input_weight: Optional[float] = None,
) -> LqrDesign:
    """The LQR gain u = -K x of `ridelab design lqr` for the scenario's model linearised
    about static equilibrium, minimising J = integral of (sum w_o y_o^2 + sum w_s x_s^2 +
    rho sum u^2) dt. Weights default to the scenario's [design.lqr] table; `outputs`
    ({channel: weight, 1/unit^2}), `states` ({state: weight}) and `input_weight` (rho,
    1/N^2) replace its parts. The result carries its verification: P, the relative
    Riccati residual and the closed-loop eigenvalues (python-control's lqr returns K, S,
    E; these are K, P, closed_loop_eigenvalues)."""
    return _ridelab.design_lqr(scenario, outputs, states, input_weight)
