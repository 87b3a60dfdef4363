"""Scenarios: their tables as typed objects, and the rules a scenario must keep.

A scenario is data: the paper's studies are files in ``compliant/scenarios/data``
(:mod:`compliant.scenarios.source` finds and reads them). Every table becomes a
validated dataclass that the scenario keeps (:mod:`compliant.scenarios.coerce`); an
unknown key, a wrong type or a value that a dataclass refuses raises
:class:`ScenarioError` with a one-line message naming the key.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numeric import check_params
from ..arm.params import ArmParams
from ..control.registry import COMPENSATORS
from ..control.supervisor import SupervisorParams
from ..models import (
    FaultParams,
    ForceSensorParams,
    ProfileParams,
    ProximitySensorParams,
    ServoAxisParams,
    SurfaceParams,
    VirtualSurfaceParams,
)
from ..robot.params import RobotParams, ToolParams
from ..robot.path import Path, PathParams
from .coerce import ScenarioError, build_dataclass, coerce
from .source import builtin_names, parse_override, read, set_key

__all__ = [
    "ARRAY_SECTIONS",
    "Moment",
    "Proximity",
    "Reference",
    "Scenario",
    "ScenarioError",
    "Setpoint",
    "Target",
    "builtin_names",
    "load",
    "parse_override",
    "with_arrays",
    "with_values",
]


@dataclass(frozen=True, slots=True)
class Reference:
    """Reference position along the surface normal and tangent trajectory (Section 6).

    The normal reference ``x_r`` (in, or m) is applied as a step at ``t = 0`` from rest
    at ``x0`` (default: on the surface) or, with ``approach_speed`` (in/s, or m/s) > 0,
    reached from ``x0`` at that speed (an approach that meets the surface at it). The
    tangent position (in, or m) follows
    ``s(t) = s0 + s_travel (1 - cos(pi t / s_duration)) / 2`` (the paper's
    ``x_r = x_i - 2.5 (1 - cos(pi t/5))`` is ``s_travel = -5``, ``s_duration = 5``).
    """

    x_r: float
    x0: float | None = None
    s0: float = 0.0
    s_travel: float = 0.0
    s_duration: float = 1.0
    approach_speed: float = 0.0

    def __post_init__(self) -> None:
        check_params(self, positive=("s_duration",), nonnegative=("approach_speed",))
        if self.x0 is not None and not np.all(np.isfinite(self.x0)):
            raise ValueError(f"Reference.x0 must be finite, got {self.x0!r}")


@dataclass(frozen=True, slots=True)
class Setpoint:
    """Force setpoint of an admittance run: ``F_r`` reached over ``rise_time`` by a cosine.

    ``F_r(t) = F_r (1 - cos(pi t / rise_time)) / 2`` for ``t < rise_time``, then ``F_r``
    (Section 6.1: ``F_r = 10``, ``rise_time = 1``); ``rise_time = 0`` is a step.
    """

    F_r: float
    rise_time: float = 0.0

    def __post_init__(self) -> None:
        check_params(self, nonnegative=("rise_time",))


@dataclass(frozen=True, slots=True)
class Target:
    """Target dynamics (62) against which a fixed compliance run is judged (``F_target``)."""

    tau_m: float
    k_m: float
    k_d: float = 0.0
    k_s: float = 1.0

    def __post_init__(self) -> None:
        check_params(self, positive=("tau_m", "k_m"), nonnegative=("k_d", "k_s"))


@dataclass(frozen=True)
class Proximity:
    """Proximity control (Section 3): follow a profile at a distance (9), or avoid an object (8).

    ``follow``: a proximity sensor (``sensor``) on the end-effector keeps
    ``distance_target`` (mm) from ``profile``. ``avoid``: the fictitious surface of
    ``object`` pushes with force ``F_v``, kept below ``F_T``.
    """

    mode: str
    distance_target: float
    F_T: float
    sensor: ProximitySensorParams
    profile: ProfileParams
    object: VirtualSurfaceParams


def _proximity(table: Any) -> Proximity:
    if not isinstance(table, dict):
        raise ScenarioError(f"proximity: expected a table, got {table!r}")
    allowed = {"mode", "distance_target", "F_T", "sensor", "profile", "object"}
    for key in table:
        if key not in allowed:
            raise ScenarioError(
                f"proximity.{key}: unknown key (allowed: {', '.join(sorted(allowed))})"
            )
    mode = table.get("mode")
    if mode not in ("follow", "avoid"):
        raise ScenarioError(f"proximity.mode: expected 'follow' or 'avoid', got {mode!r}")
    distance = coerce(table.get("distance_target", 350.0), float, "proximity.distance_target")
    F_T = coerce(table.get("F_T", 1.0), float, "proximity.F_T")
    sensor = build_dataclass(ProximitySensorParams, table.get("sensor", {}), "proximity.sensor")
    if mode == "follow" and not sensor.d_near < distance < sensor.d_far:
        raise ScenarioError(
            f"proximity.distance_target: {distance} mm is outside the sensor's range "
            f"{sensor.d_near}-{sensor.d_far} mm"
        )
    if not (math.isfinite(F_T) and F_T > 0):
        raise ScenarioError(f"proximity.F_T: must be finite and > 0, got {F_T!r}")
    return Proximity(
        mode,
        distance,
        F_T,
        sensor,
        build_dataclass(ProfileParams, table.get("profile", {}), "proximity.profile"),
        build_dataclass(VirtualSurfaceParams, table.get("object", {}), "proximity.object"),
    )


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; ``data`` is the merged TOML table it was built from."""

    name: str
    description: str
    units: str
    duration: float
    dt: float
    axis: ServoAxisParams | None
    arm: ArmParams | None
    surface: SurfaceParams
    sensor: ForceSensorParams
    reference: Reference
    controller_type: str
    controller: Any  # the parameters of COMPENSATORS[controller_type], at dt
    setpoint: Setpoint | None
    target: Target | None
    proximity: Proximity | None
    supervisor: SupervisorParams | None
    faults: FaultParams
    sweep: tuple[str, tuple[Any, ...]] | None
    data: dict[str, Any]
    robot: RobotParams | None = None  # a robot scenario: the task on a real arm (SI)
    path: PathParams | None = None  # a robot scenario's path in the tangent plane
    tool: ToolParams | None = None  # the load of a robot simulator's tool
    moment: Moment | None = None  # a robot scenario's moment loops (robot.selection)

    @property
    def samples(self) -> int:
        """Number of control samples, ``t = 0, dt, ..., duration``."""
        return round(self.duration / self.dt) + 1


_TOP_KEYS = {"name", "description", "units", "duration", "dt"}

#: The most samples a run may have (duration / dt): beyond any memory, and what an
#: integer count still holds exactly.
MAX_SAMPLES = 1e15
#: The unit systems a scenario's ``units`` may start with: length and time (then force).
UNIT_SYSTEMS = ("in, s", "m, s")
_SECTIONS = {
    "axis",
    "moment",
    "arm",
    "robot",
    "path",
    "tool",
    "proximity",
    "supervisor",
    "faults",
    "environment",
    "sensor",
    "reference",
    "setpoint",
    "target",
    "controller",
    "sweep",
}


def _axis(table: Any) -> ServoAxisParams:
    if isinstance(table, dict) and {"a", "b"} & set(table):
        from_ab = {"a": float, "b": float, "K_m": float}
        for key in table:
            if key not in from_ab:
                raise ScenarioError(f"axis.{key}: unknown key with a, b (allowed: a, b, K_m)")
        missing = [k for k in from_ab if k not in table]
        if missing:
            raise ScenarioError(f"axis: missing {', '.join(missing)}")
        args = {k: coerce(v, float, f"axis.{k}") for k, v in table.items()}
        try:
            return ServoAxisParams.from_ab(**args)
        except ValueError as exc:
            raise ScenarioError(f"axis: {exc}") from None
    return build_dataclass(ServoAxisParams, table, "axis")


def validate(data: dict[str, Any], where: str) -> Scenario:
    """The scenario of the merged TOML table ``data`` (``where``: its name, for messages)."""
    for key in data:
        if key not in _TOP_KEYS | _SECTIONS:
            allowed = ", ".join(sorted(_TOP_KEYS | _SECTIONS))
            raise ScenarioError(f"{key}: unknown key (allowed: {allowed})")
    proximity = _proximity(data["proximity"]) if "proximity" in data else None
    required = ("duration", "dt", "reference", "controller")
    for key in required if proximity else (*required, "environment"):
        if key not in data:
            raise ScenarioError(f"{where}: missing {key!r}")
    if sum(key in data for key in ("axis", "arm", "robot")) != 1:
        raise ScenarioError(f"{where}: needs exactly one plant, an [axis], an [arm] or a [robot]")
    duration = coerce(data["duration"], float, "duration")
    dt = coerce(data["dt"], float, "dt")
    if not (math.isfinite(dt) and dt > 0 and math.isfinite(duration) and duration >= dt):
        raise ScenarioError(f"need dt > 0 and duration >= dt, got dt={dt!r}, duration={duration!r}")
    if not duration / dt <= MAX_SAMPLES:
        raise ScenarioError(
            f"duration / dt = {duration / dt:.3g} samples: more than a run can hold "
            f"({MAX_SAMPLES:.0e}); shorten the duration or lengthen dt"
        )
    kind, params = _controller(data["controller"], dt, "controller")
    entry = COMPENSATORS[kind]
    mode = entry.compensator.mode
    setpoint = (
        build_dataclass(Setpoint, data["setpoint"], "setpoint") if "setpoint" in data else None
    )
    target = build_dataclass(Target, data["target"], "target") if "target" in data else None
    if proximity is not None and mode != "admittance":
        raise ScenarioError(
            f"controller.type {kind!r}: proximity control needs an admittance compensator"
        )
    if mode == "admittance" and setpoint is None and proximity is None:
        raise ScenarioError(f"controller.type {kind!r} is explicit force control: add a [setpoint]")
    if mode == "compliance" and setpoint is not None:
        raise ScenarioError(
            f"controller.type {kind!r} is compliance control: it takes no [setpoint]"
        )
    own_target = "F_m" in entry.compensator.signal_names
    if mode == "compliance" and target is None and not own_target:
        raise ScenarioError(f"controller.type {kind!r} needs a [target] to judge the force against")
    if target is not None and (own_target or mode == "admittance"):
        judged = "its own target model (62)" if own_target else "its [setpoint]"
        raise ScenarioError(f"target: controller.type {kind!r} is judged against {judged}")
    supervisor = (
        _supervisor(data["supervisor"], kind, "supervisor") if "supervisor" in data else None
    )
    sweep = None
    if "sweep" in data:
        table = data["sweep"]
        if not isinstance(table, dict) or len(table) != 1:
            raise ScenarioError(
                "sweep: expected a table with exactly one dotted key and a list of values"
            )
        ((key, values),) = table.items()
        if isinstance(values, dict):
            raise ScenarioError(
                f'sweep.{key}: write the dotted key in quotes, "{key}.<field>" = [values]'
            )
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"sweep.{key}: expected a non-empty array of values")
        sweep = (key, tuple(values))
    for name in ("name", "description", "units"):
        if name in data:
            coerce(data[name], str, name)
    units = data.get("units", "")
    if units and not units.startswith(UNIT_SYSTEMS):
        raise ScenarioError(
            f"units: {units!r} names no system the models know: start it with "
            f"{' or '.join(repr(u) for u in UNIT_SYSTEMS)} (length, time), then the force unit"
        )
    if "arm" in data and not units.startswith("in, s"):
        raise ScenarioError(
            f"units: the arm scenarios run in inch, second, pound-force ('in, s, lbf'), "
            f"got {units!r}: convert the scenario"
        )
    faults = build_dataclass(FaultParams, data.get("faults", {}), "faults")
    _check_faults(faults, duration, dt, supervisor)
    environment = data.get("environment", {})
    if "robot" not in data and environment.get("friction"):
        raise ScenarioError(
            "environment.friction: only the robot simulators model a tangent force "
            "(the one-axis plant and the arm have none)"
        )
    if "robot" not in data and "misalign" in environment:
        raise ScenarioError(
            "environment.misalign: only the robot simulators' surface has a task frame to "
            "be turned from (the one-axis plant and the arm press along one axis)"
        )
    robot = _robot(data, units, supervisor, mode) if "robot" in data else None
    return Scenario(
        name=data.get("name", where),
        description=data.get("description", ""),
        units=data.get("units", ""),
        duration=duration,
        dt=dt,
        axis=_axis(data["axis"]) if "axis" in data else None,
        arm=build_dataclass(ArmParams, data["arm"], "arm") if "arm" in data else None,
        surface=build_dataclass(SurfaceParams, data.get("environment", {}), "environment"),
        sensor=build_dataclass(ForceSensorParams, data.get("sensor", {}), "sensor"),
        reference=build_dataclass(Reference, data["reference"], "reference"),
        controller_type=kind,
        controller=params,
        setpoint=setpoint,
        target=target,
        proximity=proximity,
        supervisor=supervisor,
        faults=faults,
        sweep=sweep,
        data=data,
        robot=robot,
        path=_path(data, robot),
        tool=_tool(data),
        moment=_moment(data, dt),
    )


def _controller(table: Any, dt: float, where: str) -> tuple[str, Any]:
    """A ``[controller]`` table's compensator type and its parameters at ``dt``."""
    controller = dict(table) if isinstance(table, dict) else None
    if controller is None or "type" not in controller:
        raise ScenarioError(f"{where}: needs a 'type' (one of " + ", ".join(COMPENSATORS) + ")")
    kind = controller.pop("type")
    if kind not in COMPENSATORS:
        raise ScenarioError(f"{where}.type: unknown {kind!r} (one of {', '.join(COMPENSATORS)})")
    entry = COMPENSATORS[kind]
    params = build_dataclass(entry.params, controller, where, fixed={**entry.fixed, "dt": dt})
    return kind, params


def _supervisor(table: Any, kind: str, where: str) -> SupervisorParams:
    """A ``[supervisor]`` table for a compensator of type ``kind``."""
    supervisor = build_dataclass(SupervisorParams, table, where)
    gains = COMPENSATORS[kind].compensator.gains
    for i, (name, _, _) in enumerate(supervisor.gain_bounds):
        if name not in gains:
            adapted = ", ".join(gains) or "none"
            raise ScenarioError(
                f"{where}.gain_bounds[{i}]: {name!r} is not an adapted gain of "
                f"{kind} (adapted: {adapted})"
            )
    return supervisor


@dataclass(frozen=True)
class Moment:
    """A robot scenario's ``[moment]``: the loop of each rotation about a tangent axis that
    ``robot.selection`` makes ``"force"``. ``M_r`` (N m) is the moment held about it (0:
    a flat tool lying on the surface); ``controller_type`` and ``controller`` its
    compensator (``[moment.controller]``: any admittance law of the registry, in N m and
    rad, at the scenario's period), ``supervisor`` its limits (``[moment.supervisor]``:
    ``x_f_max`` rad, ``rate_max`` rad/s, ``F_stop`` N m, finite; ``accel_max`` rad/s^2;
    no ``contact_force`` or ``tare_samples``: the force phase and the robot loop's tare
    are the normal's; the force stop judges the low-passed moment); ``omega_f`` (rad/s):
    the measured moments' first-order low-pass (a wrist sensor reads the tool's own
    inertia as a moment: an integral law closed on that through the stiff arm rings at
    once; ``inf``: none); ``settle_band`` (N m): a
    ``[path]`` starts once the filtered moments are within it of ``M_r`` too (the tool
    lies on the surface before it moves; ``inf``: the force alone decides)."""

    M_r: float
    omega_f: float
    settle_band: float
    controller_type: str
    controller: Any
    supervisor: SupervisorParams


def _moment(data: dict[str, Any], dt: float) -> Moment | None:
    """A robot scenario's ``[moment]``: needed when its selection controls a moment (and
    unused, though validated, where it controls none: ``--set`` may hold the rotations)."""
    selected = "robot" in data and "force" in data["robot"].get("selection", ())[3:]
    if "moment" not in data:
        if selected:
            raise ScenarioError(
                "moment: robot.selection controls a moment (rx or ry is 'force'): "
                "add a [moment] with its controller and supervisor"
            )
        return None
    if "robot" not in data:
        raise ScenarioError("moment: only a robot scenario controls moments (robot.selection)")
    table = data["moment"]
    if not isinstance(table, dict):
        raise ScenarioError("moment: expected a table")
    for key in table:
        if key not in ("M_r", "omega_f", "settle_band", "controller", "supervisor"):
            raise ScenarioError(
                f"moment.{key}: unknown key (allowed: M_r, omega_f, settle_band, controller, "
                f"supervisor)"
            )
    for key in ("controller", "supervisor"):
        if key not in table:
            raise ScenarioError(f"moment: missing {key!r}")
    named = table["controller"].get("type") if isinstance(table["controller"], dict) else None
    entry = COMPENSATORS.get(named) if isinstance(named, str) else None
    if entry is not None and entry.compensator.mode != "admittance":
        raise ScenarioError(
            f"moment.controller.type {named!r} is compliance control: a moment is held by "
            f"an admittance law (explicit moment control)"
        )
    kind, params = _controller(table["controller"], dt, "moment.controller")
    supervisor = _supervisor(table["supervisor"], kind, "moment.supervisor")
    for name, off in (("contact_force", 0.0), ("tare_samples", 0)):
        if getattr(supervisor, name) != off:
            raise ScenarioError(
                f"moment.supervisor.{name}: the moment loop has none (the robot loop tares "
                f"the moments with the force, and the normal's supervisor judges contact)"
            )
    _require_limits(supervisor, "moment.supervisor", "angle, rate and moment")
    M_r = coerce(table.get("M_r", 0.0), float, "moment.M_r")
    if not math.isfinite(M_r):
        raise ScenarioError(f"moment.M_r: must be finite (N m), got {M_r!r}")
    omega_f = coerce(table.get("omega_f", math.inf), float, "moment.omega_f")
    if not omega_f > 0.0:
        raise ScenarioError(f"moment.omega_f: must be > 0 (rad/s; inf: no filter), got {omega_f!r}")
    settle_band = coerce(table.get("settle_band", math.inf), float, "moment.settle_band")
    if not settle_band > 0.0:
        raise ScenarioError(
            f"moment.settle_band: must be > 0 (N m; inf: the force alone), got {settle_band!r}"
        )
    return Moment(M_r, omega_f, settle_band, kind, params, supervisor)


def _path(data: dict[str, Any], robot: RobotParams | None) -> PathParams | None:
    """A robot scenario's ``[path]`` (robot scenarios only: the simulated plants have
    their reference's ``s_travel``), moving along no axis its selection holds."""
    if "path" not in data:
        return None
    if robot is None:
        raise ScenarioError(
            "path: only a robot scenario moves along a [path] (the simulated plants: "
            "reference.s_travel)"
        )
    params = build_dataclass(PathParams, data["path"], "path")
    track = Path.of(params)
    points = np.array([track.point(s) for s in np.linspace(0.0, track.length, 2001)])
    for i, axis in enumerate(("x", "y")):
        off = float(np.max(np.abs(points[:, i])))
        if robot.mode(axis) == "hold" and off > 1e-9:
            raise ScenarioError(
                f"path: moves {off * 1e3:.3g} mm along the task frame's {axis}, which "
                f"robot.selection holds (make it 'path')"
            )
    return params


def _tool(data: dict[str, Any]) -> ToolParams | None:
    """A robot scenario's ``[tool]``: the load its simulators' tool carries."""
    if "tool" not in data:
        return None
    if "robot" not in data:
        raise ScenarioError("tool: only the robot simulators carry a [tool] load")
    return build_dataclass(ToolParams, data["tool"], "tool")


def _check_faults(faults: FaultParams, duration: float, dt: float, supervisor: Any) -> None:
    """Refuse faults that the run cannot have: outside it, held back longer than it
    lasts, or dropped samples with no supervisor to bridge them."""
    samples = round(duration / dt) + 1
    for name in ("delay", "jitter"):
        value = getattr(faults, name)
        if value >= samples:
            raise ScenarioError(
                f"faults.{name}: {value} samples, longer than the run ({samples} samples)"
            )
    times = [("nonfinite", t) for t in faults.nonfinite]
    times += [("drop_windows", t) for w in faults.drop_windows for t in w]
    times += [("bursts", t) for b in faults.bursts for t in b[:2]]
    for name, t in times:
        if not 0.0 <= t <= duration:
            raise ScenarioError(
                f"faults.{name}: t = {t!r} s is outside the run (0 to {duration} s)"
            )
    if supervisor is None and (faults.drop_rate > 0 or faults.drop_windows):
        raise ScenarioError(
            "faults: dropped samples need a [supervisor] to bridge them (its max_dropped)"
        )


#: What the robot simulators model of a scenario's ``[environment]``.
ROBOT_SURFACE = (
    "x_e",
    "k_en",
    "c_e",
    "changes",
    "friction",
    "strips",
    "strip_width",
    "misalign",
)


def _require_limits(supervisor: SupervisorParams, where: str, what: str) -> None:
    """A robot's supervisor (``where``) with finite ``x_f_max``, ``rate_max`` and
    ``F_stop`` (``what`` they limit, for the message)."""
    for name in ("x_f_max", "rate_max", "F_stop"):
        if not math.isfinite(getattr(supervisor, name)):
            raise ScenarioError(
                f"{where}.{name}: a robot scenario needs a finite limit ({what} limits "
                f"are mandatory on hardware)"
            )


def _robot(data: dict[str, Any], units: str, supervisor: Any, mode: str) -> RobotParams:
    """A robot scenario's ``[robot]``: in SI, supervised with finite limits, admittance."""
    if not units.startswith("m, s"):
        raise ScenarioError(
            f"units: a robot scenario is in metres, seconds and newtons ('m, s, N'), "
            f"got {units!r}: the robot's interface is SI, and nothing is converted"
        )
    if supervisor is None:
        raise ScenarioError("supervisor: a robot scenario needs a [supervisor] with limits")
    _require_limits(supervisor, "supervisor", "force, displacement and rate")
    if "sweep" in data or "proximity" in data or "faults" in data:
        raise ScenarioError("robot: a robot scenario takes no [sweep], [proximity] or [faults]")
    unmodelled = sorted(set(data.get("environment", {})) - set(ROBOT_SURFACE))
    if unmodelled:
        raise ScenarioError(
            f"environment.{unmodelled[0]}: a robot scenario's surface (the simulators') takes "
            f"only {', '.join(ROBOT_SURFACE)}"
        )
    return build_dataclass(RobotParams, data["robot"], "robot")


def load(name_or_path: str, overrides: list[str] | tuple[str, ...] = ()) -> Scenario:
    """A built-in scenario by name, or a TOML file by path, with ``KEY=VALUE`` overrides."""
    data = read(name_or_path)
    for text in overrides:
        path, value = parse_override(text)
        set_key(data, path, value)
    return validate(data, name_or_path)


def with_values(scenario: Scenario, values: dict[str, Any]) -> Scenario:
    """A copy of ``scenario`` with dotted keys set to values (numbers, strings, booleans,
    arrays: data, not text) and no sweep: one case of a sweep, one run of a campaign."""
    data = copy.deepcopy(scenario.data)
    data.pop("sweep", None)
    for key, value in values.items():
        set_key(data, key, value)
    return validate(data, scenario.name)


#: The sections whose numbers a chunk of runs may hold as arrays, and where they live.
ARRAY_SECTIONS = {
    "environment": "surface",
    "sensor": "sensor",
    "controller": "controller",
    "reference": "reference",
    "setpoint": "setpoint",
    "target": "target",
}


def with_arrays(scenario: Scenario, values: dict[str, np.ndarray]) -> Scenario:
    """``scenario`` with dotted keys ``<section>.<field>`` (of ``ARRAY_SECTIONS``) set to
    arrays of ``n`` runs' numbers: one scenario for a chunk of runs, built at array speed.

    The parameter objects are rebuilt with the arrays, which checks every run's numbers
    elementwise, with the rules of a single run; where a run is refused, the error is
    that of :func:`with_values` for the first refused value, naming the key.
    """
    sections: dict[str, dict[str, np.ndarray]] = {}
    for key, column in values.items():
        section, _, name = key.partition(".")
        if section not in ARRAY_SECTIONS or not name or "." in name:
            raise ScenarioError(f"{key}: not a number a chunk of runs can hold as an array")
        sections.setdefault(ARRAY_SECTIONS[section], {})[name] = np.asarray(column)
    changes = {}
    for attr, named in sections.items():
        try:
            changes[attr] = dataclasses.replace(getattr(scenario, attr), **named)
        except (TypeError, ValueError):
            for key, column in values.items():  # find the first run refused, and say why
                for value in column:
                    with_values(scenario, {key: value.item()})
            raise
    return dataclasses.replace(scenario, **changes)
