"""Type stubs of the Rust extension module ``arslrm_rs._core``."""

import os
from typing import Any, Dict, KeysView, List, Literal, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

from .results import Execution, Risk

__version__: str

#: Column names of a recorded flight, in CSV order (``Trace::COLUMNS`` of the core).
TRACE_COLUMNS: Tuple[str, ...]

#: Full names of the planner strengths, weakest first (``PlannerKind::ALL``).
PLANNERS: Tuple[str, ...]

#: (planned, executed) colours of each planner, after the paper's figures.
PLANNER_COLOURS: Dict[str, Tuple[str, str]]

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

class DocumentError(ArslrmError):
    """A plan.json text does not read (not JSON, a missing or inconsistent field, another schema version)."""

class Params:
    """Physical parameters of the vehicle (Table 1 of the paper), SI units.

    ``Params(**kwargs)`` starts from Table 1 and overrides the given fields;
    an unknown keyword is a TypeError, an invalid value (NaN, out of range) a
    ValueError naming the field. Setting an attribute validates the same way.
    The fields are the core's ``VehicleParams`` (``to_dict()`` lists them; a
    test keeps this stub's list equal to it). The drivetrain constants of the
    energy model (``[vehicle.drivetrain]``: rho, rotor_disks, figure_of_merit,
    motor_efficiency, arm_efficiency, arm_copper_loss) are the dict
    ``drivetrain``, set with ``Params(drivetrain={...})`` and kept by every
    other change.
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
    def __init__(self, *, drivetrain: Optional[Dict[str, float]] = None, **fields: float) -> None:
        """Table 1 with the given fields replaced (any of the fields above)."""
    @property
    def drivetrain(self) -> Dict[str, Any]:
        """The [vehicle.drivetrain] table as a dict (a copy)."""
    def total_mass(self) -> float:
        """m_a + m_b + m_e [kg]."""
    def xi1(self) -> float:
        """xi_1 = m_e + lambda_b m_b [kg]."""
    def xi2(self) -> float:
        """xi_2 = m_e + lambda_b**2 m_b [kg]."""
    def to_dict(self) -> Dict[str, float]: ...
    def __eq__(self, other: object) -> bool: ...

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

def tau_ceiling(z: float, r: float, *, k1: float = 6.924, k2: float = 0.03782) -> float:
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
    def state_valid(self, q: Sequence[float]) -> bool:
        """MP-ARM's state check at (x, z, q7): the level footprint keeps the margin and limits."""
    def motion_valid(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """MP-ARM's edge check from a to b, each (x, z, q7): every pose between certified clear."""
    def with_values(self, changes: Dict[str, Any], origin: Optional[str] = None) -> Scenario:
        """This scenario with fields replaced by dotted path ({"aero.k1": 6.2});
        validated again, ScenarioError names the field."""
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
    def planner(self) -> Dict[str, Any]:
        """The [planner] table: the search settings."""
    @property
    def objective(self) -> Dict[str, Any]:
        """The [objective] table: the cost weights and the energy model."""
    @property
    def ensemble(self) -> Dict[str, Any]:
        """The [ensemble] table: MP-ARM-RADA's perturbed worlds."""
    def to_toml(self) -> str: ...
    def tau_map(self, *, aero: bool = True) -> TauMap:
        """tau at the map's grid nodes: x (nx,), z (nz,), tau (nz, nx), NaN where non-flyable."""
    def tau_at(self, x: float, z: float) -> TauSample:
        """Exact tau at a rotor centre."""
    def clearance(self, q: Vector) -> float:
        """Distance [m] from the footprint at q to the nearest obstacle (inf without obstacles)."""
    def is_collision(self, q: Vector) -> bool:
        """Footprint at q closer than the safety margin, or outside the limits."""

Outcome = Literal["completed", "collision", "divergence"]

class Violation(TypedDict):
    t: float
    q: Tuple[float, float, float, float]
    clearance: float
    obstacle: Optional[str]
    out_of_limits: bool

class Divergence(TypedDict):
    t: float
    reason: Literal["state_nan", "speed_runaway"]

class Record:
    """Dictionary-style read access to a result (the base of Flight and Plan)."""

    def __getitem__(self, key: str) -> Any: ...
    def __contains__(self, key: object) -> bool: ...
    def get(self, key: str, default: Any = None) -> Any: ...
    def keys(self) -> KeysView[str]: ...
    def to_dict(self) -> Dict[str, Any]: ...

class Flight(Record):
    """A recorded flight and its measurements (what :func:`fly` returns).

    Every column of TRACE_COLUMNS is a float64 array attribute (``f.q1``) of
    one length; the measurements are attributes too. ``f["q1"]``,
    ``f.get(key)``, ``f.keys()`` and ``f.to_dict()`` give the same entries
    dict-style (``"violation"`` and ``"first_violation"`` are the same).
    Pickles and copies (columns bit for bit).
    """

    t: FloatArray
    q1: FloatArray
    q3: FloatArray
    q5: FloatArray
    q7: FloatArray
    u1: FloatArray
    u3: FloatArray
    u5: FloatArray
    u7: FloatArray
    f3_cmd: FloatArray
    t2_cmd: FloatArray
    t7: FloatArray
    f3: FloatArray
    t2: FloatArray
    tau_left: FloatArray
    tau_right: FloatArray
    clearance: FloatArray
    pitch_ref: FloatArray
    end_effector_error: float
    tracking_rms: float
    tracking_max: float
    energy_uav: float
    energy_arm: float
    uav_path_length: float
    arm_angular_displacement: float
    duration: float
    min_rotor_gap_above: Optional[float]
    first_violation: Optional[Violation]
    crash: Optional[Dict[str, Any]]
    """Why a flight with aerodynamics crashed: kind ("aerodynamic" or
    "dynamic"), t, part, obstacle, rotor_gap_above, rotor_gap_below, tau,
    no_aero_violation_t (None for a clear flight)."""
    @property
    def outcome(self) -> Outcome: ...
    @property
    def violation(self) -> Optional[Violation]:
        """The first violation (obstacle by name), or None."""
    @property
    def divergence(self) -> Optional[Divergence]: ...
    @property
    def collided(self) -> bool:
        """The flight violated the margin or the limits, or diverged."""
    @property
    def min_clearance(self) -> Optional[float]:
        """Smallest exact clearance [m] (None without obstacles)."""
    def to_pandas(self) -> Any:
        """The TRACE_COLUMNS as a pandas DataFrame, one row per step (needs pandas)."""
    @property
    def verdict(self) -> str:
        """``collision-free``, ``COLLISION at t = ...`` or ``DIVERGED at t = ...``."""
    @property
    def aero(self) -> bool:
        """Flown with aerodynamic effects."""
    @property
    def measurements(self) -> Dict[str, Optional[float]]:
        """end_effector_error, tracking_rms, tracking_max, energies, path, duration, min_clearance."""
    def __getattr__(self, name: str) -> Any: ...

def fly(
    scenario: Scenario,
    waypoints: Sequence[Vector],
    *,
    durations: Union[None, float, Sequence[float]] = None,
    aero: bool = True,
    hold_s: Optional[float] = None,
) -> Flight:
    """Flies min-jerk moves through waypoints (q1, q3, q7), from a level hover at the first.

    durations: seconds per move (one number for all, or len(waypoints) - 1
    numbers, each in (0, 600]); default: the planner's timing (1.875 *
    max(dist / v_max, |dq7| / w_max), at least 0.5 s), rounded up to whole
    controller periods. The arm moves literally from one q7 to the next (no
    wrapping). hold_s: hover after the last move (default the scenario's
    sim.hold_s). A flight lasts at most 600 s. Bad input is a ValueError
    naming the field (``durations[1]``, ``hold_s``). Flies in the scenario's
    cached world; Ctrl-C cancels (KeyboardInterrupt).
    """

PlannerName = Literal["mp-arm", "da", "ada", "rada", "mp-arm-da", "mp-arm-ada", "mp-arm-rada"]

class Planning(TypedDict):
    solved: bool
    status: Literal["solved", "no_solution"]
    stop: Literal["iterations", "time_limit", "cancelled"]
    iterations: int
    nodes: int
    time_s: float
    cost: Optional[float]
    cost_tree: Optional[float]
    shortcuts: int
    e_uav: float
    e_arm: float
    arm_travel: float
    smoothing: Optional[Dict[str, Any]]
    rest_to_rest: Optional[Dict[str, float]]
    validations: int
    rewires: int
    rewires_refused: int
    cost_history: List[Dict[str, float]]
    waypoints: List[List[float]]

class Plan(Record):
    """A plan and its execution with aerodynamics: the CLI's ``plan.json``.

    ``r["planning"]`` etc. give the same as the properties; ``to_json()`` is
    the CLI's file byte for byte (apart from wall-clock times) for the same
    scenario, planner and seed. Pickles and copies through its JSON and its
    ``tree``.
    """

    @staticmethod
    def from_json(text: str, origin: str = "<string>") -> Plan:
        """Reads a plan.json text; DocumentError (or ScenarioError for its scenario_toml)."""
    def to_json(self) -> str: ...
    @property
    def planner(self) -> str:
        """mp-arm, mp-arm-da, mp-arm-ada or mp-arm-rada."""
    @property
    def seed(self) -> int: ...
    @property
    def scenario(self) -> str:
        """The scenario's name."""
    @property
    def solved(self) -> bool: ...
    @property
    def cost(self) -> Optional[float]: ...
    @property
    def planning(self) -> Planning: ...
    @property
    def reference(self) -> Dict[str, Any]:
        """kind ("rest_to_rest" or "smooth"); t, q1, q3, q5, q7, v1, v3, v7, a1, a3, a7
        (float64 arrays of k_end + 1 samples); segments (the path's rest-to-rest
        edges), knots (a smooth reference's, empty otherwise), dt, k_end."""
    @property
    def execution(self) -> Optional[Execution]:
        """None when not executed; else an :class:`arslrm_rs.results.Execution` (item
        access as a dict): every TRACE_COLUMNS array, the measurements, outcome,
        collided, min_clearance, first_violation and divergence; ``to_pandas()``."""
    @property
    def scenario_toml(self) -> str: ...
    @property
    def tree(self) -> Optional[FloatArray]:
        """The planner's tree: float64 array of shape (n, 2, 3), edge i from parent
        ``tree[i, 0]`` to child ``tree[i, 1]``, each ``(q1, q3, q7)``; one edge per
        node but the root (the start). None for a Plan read from JSON (not in plan.json).
        The plan's waypoints are tree nodes, except those a shortcut made."""
    def replay(
        self,
        *,
        aero: bool = True,
        scenario: Optional[Scenario] = None,
        dt: Optional[float] = None,
        scheme: Optional[Literal["rk3", "rk4"]] = None,
    ) -> Flight:
        """Flies the plan again in its embedded scenario (``arslrm simulate``), or on
        purpose in ``scenario``'s world (``simulate --scenario FILE``: the same step and
        start pose, DocumentError otherwise; the plan's own scheme); ``dt`` [s] flies the
        same reference at a finer integration step, the plan's divided by a whole number
        (``simulate --dt``), ``scheme`` by another Runge-Kutta scheme than the plan's
        ``sim.scheme`` (``simulate --scheme``; ValueError naming ``scheme`` for another
        name)."""
    def trajectory(
        self,
        *,
        rate: float = 50.0,
        frame: Literal["ned", "enu", "plane"] = "ned",
        unsafe_ok: bool = False,
        pandas: Optional[bool] = None,
    ) -> Any:
        """The validated trajectory for a flight stack (``arslrm export``), sampled at
        ``rate`` Hz in ``frame`` (the scenario's [frame] places the plane): t; x y z
        (no y in the plane), vx.., ax.., jx..; yaw, yawspeed; pitch, pitch_rate,
        pitch_acc; q7, q7_rate, q7_acc; f3_ff, t2_ff, t7_ff; and the validated flight's
        tau_left, tau_right, clearance. A pandas DataFrame when ``pandas`` (None: when
        pandas imports), else a dict of numpy arrays. A plan whose flight collided
        raises ValueError unless ``unsafe_ok``."""
    def export(
        self,
        format: Literal["px4", "ros2", "poly", "csv"],
        *,
        rate: float = 50.0,
        mcap: bool = False,
        unsafe_ok: bool = False,
    ) -> bytes:
        """The bytes of ``arslrm export --format FORMAT`` (px4: CSV, or MCAP with ``mcap``)."""
    def risk(
        self, *, runs: int = 200, seed: Optional[int] = None, threads: Optional[int] = None
    ) -> Risk:
        """The plan flown in ``runs`` perturbed worlds of its scenario's [uncertainty]
        (``arslrm risk``): a :class:`arslrm_rs.results.Risk` over the risk.json document
        (``.probability``, ``.interval``, ``.flights``, ``to_pandas()``; item access:
        ``["risk"]``: collisions, probability,
        interval (95 % Wilson), min_clearance stats, worst case, every flight).
        seed: of the worlds (default: the plan's). Ctrl-C cancels."""

def plan(
    scenario: Scenario,
    *,
    planner: PlannerName = "ada",
    seed: Optional[int] = None,
    iterations: Optional[int] = None,
    time_limit: Optional[float] = None,
    threads: Optional[int] = None,
    execute: bool = True,
    ensemble: Optional[int] = None,
) -> Plan:
    """Plans with MP-ARM / -DA / -ADA / -RADA and, if solved and execute, flies the plan with aerodynamics.

    seed, iterations, time_limit override the scenario's [planner] table
    (checked by the core: a ValueError names ``planner.<field>``; an explicit
    iterations is a hard budget: planner.max_iterations does not extend it); threads:
    worker threads (0: all cores, None: the global pool; the plan does not
    depend on it); ensemble: MP-ARM-RADA's perturbed worlds per edge
    (ensemble.members). Ctrl-C cancels (KeyboardInterrupt).
    """

def _scenario_from_toml(text: str, origin: str) -> Scenario: ...
# (planners, runs, seed, perturb): the arguments of arslrm_rs.campaign that fix the runs.
_CampaignSpec = Tuple[List[str], int, int, int]

def _campaign_jobs(scenario: Scenario, spec: _CampaignSpec) -> List[Tuple[str, int]]: ...
def _campaign_batch(
    scenario: Scenario,
    spec: _CampaignSpec,
    jobs: List[Tuple[str, int]],
    threads: Optional[int] = None,
    stop: Optional[Any] = None,
) -> str:
    """Some (planner, seed) runs without the GIL, their rows as a JSON array; stop: an object
    with is_set() (a threading.Event) that cancels the batch when set."""
def _campaign_report(
    scenario: Scenario, spec: _CampaignSpec, batches: List[str], started_unix_s: float, total_time_s: float
) -> Dict[str, str]: ...
def _campaign_local(scenario: Scenario, spec: _CampaignSpec, threads: Optional[int] = None) -> Dict[str, str]: ...
def _write_files(dir: str, files: List[Tuple[str, str]]) -> List[str]:
    """Writes (name, text) files into dir as the CLI does (temporaries renamed under the directory's lock)."""
