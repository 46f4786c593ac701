"""arslrm_rs: Python bindings of arslrm.

Dynamics (eq. 3-5), rotor geometry (eq. 11), the aerodynamic models
(eq. 8-10, 12), scenarios, closed-loop flights and the MP-ARM / -DA / -ADA
planners of Caballero et al. (2020), implemented in Rust.

Units are SI (m, kg, s, rad, N, N m). ``q = (q1, q3, q5, q7)`` is the UAV
centre of mass x, z, the UAV pitch and the arm joint angle; waypoints and
start poses are ``(q1, q3, q7)`` with the pitch left to the controller.

:func:`plan` returns a :class:`Plan` (the ``plan.json`` document of the
CLI, with numpy columns) and :func:`fly` a :class:`Flight`; both also allow
dict-style access (``r["planning"]["solved"]``, ``f["q1"]``).

Plotting helpers live in :mod:`arslrm_rs.plot` (needs matplotlib);
:func:`campaign` runs the paper's validation in this process, on an executor
or on a Dask cluster, with a checkpoint to resume from
(:mod:`arslrm_rs.campaign`).
"""

from ._core import (
    PLANNER_COLOURS,
    PLANNERS,
    TRACE_COLUMNS,
    ArslrmError,
    DocumentError,
    Flight,
    Model,
    Params,
    Plan,
    Record,
    PlanningError,
    Scenario,
    ScenarioError,
    SimulationError,
    __version__,
    aero_apply,
    aero_split,
    end_effector,
    fly,
    plan,
    rotor_positions,
    tau_ceiling,
    tau_ground,
    wrap_angle,
)
from .campaign import Campaign, CheckpointError, campaign
from .results import Execution, Risk

__all__ = [
    "PLANNER_COLOURS",
    "PLANNERS",
    "TRACE_COLUMNS",
    "ArslrmError",
    "Campaign",
    "CheckpointError",
    "DocumentError",
    "Execution",
    "Flight",
    "Model",
    "Params",
    "Plan",
    "Risk",
    "Record",
    "PlanningError",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "__version__",
    "aero_apply",
    "aero_split",
    "campaign",
    "end_effector",
    "fly",
    "plan",
    "rotor_positions",
    "tau_ceiling",
    "tau_ground",
    "wrap_angle",
]
