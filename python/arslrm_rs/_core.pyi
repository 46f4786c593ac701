"""Type stubs of the Rust extension module ``arslrm_rs._core``."""

import os
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: Column names of a recorded flight, in CSV order (``pitch_ref`` comes on top).
TRACE_COLUMNS: Tuple[str, ...]

FloatArray = npt.NDArray[np.float64]
#: Anything numpy can read as a 1-D float array: list, tuple, ndarray.
Vector = Union[Sequence[float], npt.ArrayLike]
Pose = Tuple[float, float, float]
Point = Tuple[float, float]

class ArslrmError(Exception):
    """Base class of every error raised by arslrm_rs (a Rust panic is reported as this class)."""

class ScenarioError(ArslrmError):
    """A scenario could not be read, parsed or validated.

    The message is ``origin:line: field: message`` (or ``origin:line:column:
    message`` for syntax and type errors, ``cannot read PATH: ...`` for I/O).
    """

    origin: str
    field: Optional[str]
    line: Optional[int]

class SimulationError(ArslrmError):
    """The closed-loop simulator could not be assembled."""

class PlanningError(ArslrmError):
    """The planner refused to start (start pose in collision, bad configuration)."""

class Params:
    """Physical parameters of the vehicle (Table 1 of the paper), SI units.

    ``Params(**kwargs)`` starts from Table 1 and overrides the given fields;
    an unknown keyword is a TypeError, an invalid value (NaN, out of range) a
    ValueError. Setting an attribute validates the same way.
    """

    m_a: float
    i_a: float
    m_b: float
    lambda_b: float
    i_b: float
    m_e: float
    w: float
    h: float
    d1: float
    d3: float
    r: float
    l_b: float
    g: float
    def __init__(
        self,
        *,
        m_a: float = 5.0,
        i_a: float = 0.093,
        m_b: float = 0.3,
        lambda_b: float = 0.5,
        i_b: float = 0.025,
        m_e: float = 0.05,
        w: float = 1.2,
        h: float = 0.4,
        d1: float = 0.41,
        d3: float = 0.2,
        r: float = 0.19,
        l_b: float = 1.0,
        g: float = 9.81,
    ) -> None: ...
    def total_mass(self) -> float:
        """m_a + m_b + m_e [kg]."""
    def xi1(self) -> float:
        """xi_1 = m_e + lambda_b m_b [kg]."""
    def xi2(self) -> float:
        """xi_2 = m_e + lambda_b**2 m_b [kg]."""
    def to_dict(self) -> Dict[str, float]: ...
    def __eq__(self, other: object) -> bool: ...
    def __getnewargs_ex__(self) -> Tuple[Tuple[()], Dict[str, float]]: ...

class Model:
    """Equations of motion A(q) u' = B(q, u, F3, T2, T7) (eq. 3-5).

    ``q = (q1, q3, q5, q7)`` and ``u = q'`` accept any sequence or array of 4
    finite floats (else ValueError).
    """

    def __init__(self, params: Optional[Params] = None) -> None: ...
    @property
    def params(self) -> Params: ...
    def mass_matrix(self, q: Vector) -> FloatArray:
        """A(q) of eq. (4), shape (4, 4)."""
    def forcing(self, q: Vector, u: Vector, f3: float, t2: float, t7: float) -> FloatArray:
        """B(q, u, F3, T2, T7) of eq. (5), shape (4,)."""
    def accelerations(
        self, q: Vector, u: Vector, f3: float, t2: float, t7: float
    ) -> FloatArray:
        """u' = A^-1 B, shape (4,)."""
    def energy(self, q: Vector, u: Vector) -> float: ...
    def kinetic_energy(self, q: Vector, u: Vector) -> float: ...
    def potential_energy(self, q: Vector) -> float: ...
    def hover_inputs(self, theta: float) -> Tuple[float, float, float]:
        """(F3, T2, T7) holding the vehicle level and still, arm at absolute angle theta."""
    def step(
        self, q: Vector, u: Vector, f3: float, t2: float, t7: float, dt: float
    ) -> Tuple[FloatArray, FloatArray]:
        """One RK4 step of length dt with the inputs held: (q, u)."""

def rotor_positions(q: Vector, params: Optional[Params] = None) -> Tuple[Point, Point]:
    """Rotor centres ((xL, zL), (xR, zR)) of eq. (11)."""

def end_effector(q: Vector, params: Optional[Params] = None) -> Point:
    """(q1 + l_b cos(q5 + q7), q3 - l_b sin(q5 + q7))."""

def tau_ground(z: float, r: float) -> float:
    """Eq. (8), metres: 1 / (1 - (r / 4z)**2); ValueError at z <= r/4 (non-flyable) or z, r <= 0."""

def tau_ceiling(z: float, r: float, k1: float = 6.924, k2: float = 0.03782) -> float:
    """Eq. (9), metres: 1 / (1 - (r / (z + k2))**2 / k1); ValueError where singular (non-flyable)."""

def wrap_angle(a: float) -> float:
    """a wrapped to (-pi, pi]."""

def aero_split(f3: float, t2: float, d1: float) -> Tuple[float, float]:
    """(F_L, F_R) = (F3/2 + T2/(2 d1), F3/2 - T2/(2 d1)) (eq. 10 inverted)."""

def aero_apply(
    f3: float, t2: float, tau_l: float, tau_r: float, d1: float
) -> Tuple[float, float]:
    """(F3, T2) in effect when the left and right rotors see tau_l and tau_r (eq. 10, 12)."""

class Limits(TypedDict):
    x: Tuple[float, float]
    z: Tuple[float, float]

class Obstacle(TypedDict):
    name: str
    polygon: List[Point]

class Goal(TypedDict):
    point: Point
    tolerance: float

class TauMap(TypedDict):
    x: FloatArray
    z: FloatArray
    tau: FloatArray

class TauSample(TypedDict):
    tau: float
    tau_below: float
    tau_above: float
    non_flyable: bool

class Scenario:
    """A validated planning problem (a scenario TOML file)."""

    @staticmethod
    def load(path: Union[str, os.PathLike[str]]) -> Scenario:
        """Reads and validates a file; ScenarioError names file:line: field."""
    @staticmethod
    def from_toml(text: str, origin: str = "<string>") -> Scenario: ...
    @property
    def name(self) -> str: ...
    @property
    def origin(self) -> str: ...
    @property
    def safety_margin(self) -> float: ...
    @property
    def limits(self) -> Limits: ...
    @property
    def obstacles(self) -> List[Obstacle]: ...
    @property
    def start(self) -> Pose:
        """(q1, q3, q7); the pitch starts at 0."""
    @property
    def goal(self) -> Goal: ...
    @property
    def vehicle(self) -> Params: ...
    @property
    def aero(self) -> Dict[str, Any]: ...
    @property
    def controller(self) -> Dict[str, Any]: ...
    @property
    def sim(self) -> Dict[str, Any]: ...
    @property
    def planner(self) -> Dict[str, Any]: ...
    def to_toml(self) -> str: ...
    def tau_map(self, aero: bool = True) -> TauMap:
        """tau at the map's grid nodes: x (nx,), z (nz,), tau (nz, nx), NaN where non-flyable."""
    def tau_at(self, x: float, z: float) -> TauSample:
        """Exact tau at a rotor centre."""
    def clearance(self, q: Vector) -> float:
        """Distance [m] from the footprint at q to the nearest obstacle (inf without obstacles)."""
    def is_collision(self, q: Vector) -> bool:
        """Footprint at q closer than the safety margin, or outside the limits."""

Outcome = Literal["completed", "collision", "divergence", "cancelled"]

class Violation(TypedDict):
    t: float
    q: Tuple[float, float, float, float]
    clearance: float
    obstacle: Optional[str]
    out_of_limits: bool

class Divergence(TypedDict):
    t: float
    reason: str

def fly(
    scenario: Scenario,
    waypoints: Sequence[Vector],
    durations: Union[None, float, Sequence[float]] = None,
    aero: bool = True,
    hold_s: Optional[float] = None,
) -> Dict[str, Any]:
    """Flies min-jerk moves through waypoints (q1, q3, q7), from a level hover at the first.

    durations: seconds per move (one number for all, or len(waypoints) - 1
    numbers); default: the planner's timing (1.875 * max(dist / v_max,
    |dq7| / w_max), at least 0.5 s), rounded up to whole controller periods.
    The arm moves literally from one q7 to the next (no wrapping).
    hold_s: hover after the last move (default the scenario's sim.hold_s).

    Returns every column of TRACE_COLUMNS plus "pitch_ref" as float64
    arrays of equal length, "outcome" (str), "violation" (dict or None) and
    "divergence" ({"t", "reason"} or None). Ctrl-C cancels (KeyboardInterrupt).
    """

PlannerName = Literal["mp-arm", "da", "ada", "mp-arm-da", "mp-arm-ada"]

def plan(
    scenario: Scenario,
    planner: PlannerName = "ada",
    seed: Optional[int] = None,
    iterations: Optional[int] = None,
    time_limit: Optional[float] = None,
    threads: Optional[int] = None,
    execute: bool = True,
) -> Dict[str, Any]:
    """Plans with MP-ARM / -DA / -ADA and, if solved and execute, flies the plan with aerodynamics.

    Returns the plan.json document: "planning" (solved, status, cost, ...),
    "reference" (t, q1, q3, q5, q7 as arrays, segments, dt, k_end) and
    "execution" (None when not executed; else the flight columns as arrays,
    "outcome", metrics, "first_violation"). Ctrl-C cancels (KeyboardInterrupt).
    """

def _scenario_from_toml(text: str, origin: str) -> Scenario: ...
