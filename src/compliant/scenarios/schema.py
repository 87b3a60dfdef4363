"""Scenario files (TOML): loading, ``--set`` overrides and validation into typed objects.

A scenario is data: the paper's studies are files in ``compliant/scenarios/data``. Every
table maps onto a parameter dataclass; an unknown key, a wrong type or a value that the
dataclass refuses raises :class:`ScenarioError` with a one-line message naming the key.
"""

from __future__ import annotations

import copy
import math
import tomllib
import types
import typing
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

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

__all__ = [
    "Proximity",
    "Reference",
    "Scenario",
    "ScenarioError",
    "Setpoint",
    "Target",
    "builtin_names",
    "load",
    "parse_override",
]


class ScenarioError(ValueError):
    """A scenario file or override is wrong; the message names the key."""


@dataclass(frozen=True, slots=True)
class Reference:
    """Reference position along the surface normal and tangent trajectory (SPEC §6).

    The normal reference ``x_r`` is applied as a step at ``t = 0`` from rest at ``x0``
    (default: on the surface). The tangent position follows
    ``s(t) = s0 + s_travel (1 - cos(pi t / s_duration)) / 2`` (the paper's
    ``x_r = x_i - 2.5 (1 - cos(pi t/5))`` is ``s_travel = -5``, ``s_duration = 5``).
    """

    x_r: float
    x0: float | None = None
    s0: float = 0.0
    s_travel: float = 0.0
    s_duration: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is not None and not math.isfinite(value):
                raise ValueError(f"Reference.{f.name} must be finite, got {value!r}")
        if self.s_duration <= 0:
            raise ValueError(f"Reference.s_duration must be > 0, got {self.s_duration!r}")


@dataclass(frozen=True, slots=True)
class Setpoint:
    """Force setpoint of an admittance run: ``F_r`` reached over ``rise_time`` by a cosine.

    ``F_r(t) = F_r (1 - cos(pi t / rise_time)) / 2`` for ``t < rise_time``, then ``F_r``
    (Section 6.1: ``F_r = 10``, ``rise_time = 1``); ``rise_time = 0`` is a step.
    """

    F_r: float
    rise_time: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.F_r) and math.isfinite(self.rise_time)) or self.rise_time < 0:
            raise ValueError(f"Setpoint needs finite F_r and rise_time >= 0, got {self!r}")


@dataclass(frozen=True, slots=True)
class Target:
    """Target dynamics (62) against which a fixed compliance run is judged (``F_target``)."""

    tau_m: float
    k_m: float
    k_d: float = 0.0
    k_s: float = 1.0

    def __post_init__(self) -> None:
        if not all(math.isfinite(getattr(self, f.name)) for f in fields(self)):
            raise ValueError(f"Target values must be finite, got {self!r}")
        if self.tau_m <= 0 or self.k_m <= 0 or self.k_d < 0 or self.k_s < 0:
            raise ValueError(f"Target needs tau_m > 0, k_m > 0, k_d >= 0, k_s >= 0, got {self!r}")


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
    distance = _coerce(table.get("distance_target", 350.0), float, "proximity.distance_target")
    F_T = _coerce(table.get("F_T", 1.0), float, "proximity.F_T")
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
    arm: Any  # compliant.arm.ArmParams for an arm scenario (MuJoCo), else None
    surface: SurfaceParams
    sensor: ForceSensorParams
    reference: Reference
    controller_type: str
    controller: dict[str, Any]
    setpoint: Setpoint | None
    target: Target | None
    proximity: Proximity | None
    supervisor: dict[str, Any] | None  # SupervisorParams fields but dt
    faults: FaultParams
    sweep: tuple[str, tuple[Any, ...]] | None
    data: dict[str, Any]

    @property
    def samples(self) -> int:
        """Number of control samples, ``t = 0, dt, ..., duration``."""
        return round(self.duration / self.dt) + 1


_TOP_KEYS = {"name", "description", "units", "duration", "dt"}
_SECTIONS = {
    "axis",
    "arm",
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


def builtin_names() -> list[str]:
    """The names of the scenarios shipped with the package."""
    root = resources.files("compliant.scenarios") / "data"
    return sorted(p.name[: -len(".toml")] for p in root.iterdir() if p.name.endswith(".toml"))


def _read(name_or_path: str) -> dict[str, Any]:
    if name_or_path in builtin_names():
        text = (
            resources.files("compliant.scenarios") / "data" / f"{name_or_path}.toml"
        ).read_text()
        where = f"built-in scenario {name_or_path!r}"
    else:
        path = Path(name_or_path)
        if not path.is_file():
            known = ", ".join(builtin_names())
            raise ScenarioError(
                f"unknown scenario {name_or_path!r}: not a built-in ({known}) nor a file"
            )
        text, where = path.read_text(), str(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: invalid TOML: {exc}") from None


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"controller.k_i=0.2"`` -> ``(["controller", "k_i"], 0.2)``.

    The value is read as a TOML value (numbers, booleans, arrays, quoted strings); a
    value that is not valid TOML is taken as a bare string (``controller.type=pi``).

    >>> parse_override("controller.Q=[20, 1]")
    (['controller', 'Q'], [20, 1])
    """
    key, sep, value = text.partition("=")
    path = key.strip().split(".")
    if not sep or not all(part.strip() for part in path):
        raise ScenarioError(f"malformed --set {text!r}: expected KEY=VALUE with a dotted KEY")
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()
    return [part.strip() for part in path], parsed


def _apply(data: dict[str, Any], path: list[str], value: Any) -> None:
    table = data
    for i, part in enumerate(path[:-1]):
        table = table.setdefault(part, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"--set {'.'.join(path)}: {'.'.join(path[: i + 1])} is not a table")
    table[path[-1]] = value


def _coerce(value: Any, hint: Any, key: str) -> Any:
    """``value`` read from TOML as the dataclass type ``hint``, or :class:`ScenarioError`."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        return _coerce(value, options[0], key)
    if origin is typing.Literal:
        if value not in typing.get_args(hint):
            allowed = ", ".join(repr(a) for a in typing.get_args(hint))
            raise ScenarioError(f"{key}: expected one of {allowed}, got {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ScenarioError(f"{key}: expected an array, got {value!r}")
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ScenarioError(f"{key}: expected {len(args)} values, got {value!r}")
        return tuple(
            _coerce(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True))
        )
    if hint is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{key}: expected true or false, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ScenarioError(f"{key}: expected a number, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{key}: expected an integer, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{key}: expected a string, got {value!r}")
        return value
    raise ScenarioError(f"{key}: unsupported field type {hint!r}")  # pragma: no cover


def build_dataclass(
    cls: type, table: Any, section: str, *, fixed: dict[str, Any] | None = None
) -> Any:
    """``cls(**table)`` with keys checked, values coerced and refusals named by key."""
    if not isinstance(table, dict):
        raise ScenarioError(f"{section}: expected a table, got {table!r}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in fields(cls)]
    values = {}
    for key, value in table.items():
        if key not in names or key in (fixed or {}):
            allowed = ", ".join(n for n in names if n not in (fixed or {}))
            raise ScenarioError(f"{section}.{key}: unknown key (allowed: {allowed})")
        values[key] = _coerce(value, hints[key], f"{section}.{key}")
    values.update(fixed or {})
    try:
        return cls(**values)
    except TypeError as exc:
        raise ScenarioError(f"{section}: {exc}") from None
    except ValueError as exc:
        raise ScenarioError(f"{section}: {exc}") from None


def _axis(table: Any) -> ServoAxisParams:
    if isinstance(table, dict) and {"a", "b"} & set(table):
        from_ab = {"a": float, "b": float, "K_m": float}
        for key in table:
            if key not in from_ab:
                raise ScenarioError(f"axis.{key}: unknown key with a, b (allowed: a, b, K_m)")
        missing = [k for k in from_ab if k not in table]
        if missing:
            raise ScenarioError(f"axis: missing {', '.join(missing)}")
        args = {k: _coerce(v, float, f"axis.{k}") for k, v in table.items()}
        try:
            return ServoAxisParams.from_ab(**args)
        except ValueError as exc:
            raise ScenarioError(f"axis: {exc}") from None
    return build_dataclass(ServoAxisParams, table, "axis")


def _arm(table: Any) -> Any:
    """The [arm] table as ``ArmParams`` (imports MuJoCo: only arm scenarios reach here)."""
    from ..arm import ArmParams

    return build_dataclass(ArmParams, table, "arm")


def _validate(data: dict[str, Any], where: str) -> Scenario:
    for key in data:
        if key not in _TOP_KEYS | _SECTIONS:
            allowed = ", ".join(sorted(_TOP_KEYS | _SECTIONS))
            raise ScenarioError(f"{key}: unknown key (allowed: {allowed})")
    proximity = _proximity(data["proximity"]) if "proximity" in data else None
    required = ("duration", "dt", "reference", "controller")
    for key in required if proximity else (*required, "environment"):
        if key not in data:
            raise ScenarioError(f"{where}: missing {key!r}")
    if ("axis" in data) == ("arm" in data):
        raise ScenarioError(f"{where}: needs exactly one plant, an [axis] or an [arm]")
    duration = _coerce(data["duration"], float, "duration")
    dt = _coerce(data["dt"], float, "dt")
    if not (math.isfinite(dt) and dt > 0 and math.isfinite(duration) and duration >= dt):
        raise ScenarioError(f"need dt > 0 and duration >= dt, got dt={dt!r}, duration={duration!r}")
    controller = dict(data["controller"]) if isinstance(data["controller"], dict) else None
    if controller is None or "type" not in controller:
        raise ScenarioError("controller: needs a 'type' (one of " + ", ".join(COMPENSATORS) + ")")
    kind = controller.pop("type")
    if kind not in COMPENSATORS:
        raise ScenarioError(f"controller.type: unknown {kind!r} (one of {', '.join(COMPENSATORS)})")
    entry = COMPENSATORS[kind]
    build_dataclass(entry.params, {**controller, "dt": dt}, "controller", fixed=entry.fixed)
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
    if mode == "compliance" and target is None and "F_m" not in entry.compensator.signal_names:
        raise ScenarioError(f"controller.type {kind!r} needs a [target] to judge the force against")
    supervisor = None
    if "supervisor" in data:
        supervisor = dict(data["supervisor"]) if isinstance(data["supervisor"], dict) else {}
        build_dataclass(SupervisorParams, supervisor, "supervisor")
    sweep = None
    if "sweep" in data:
        table = data["sweep"]
        if not isinstance(table, dict) or len(table) != 1:
            raise ScenarioError(
                "sweep: expected a table with exactly one dotted key and a list of values"
            )
        ((key, values),) = table.items()
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"sweep.{key}: expected a non-empty array of values")
        sweep = (key, tuple(values))
    for name in ("name", "description", "units"):
        if name in data:
            _coerce(data[name], str, name)
    return Scenario(
        name=data.get("name", where),
        description=data.get("description", ""),
        units=data.get("units", ""),
        duration=duration,
        dt=dt,
        axis=_axis(data["axis"]) if "axis" in data else None,
        arm=_arm(data["arm"]) if "arm" in data else None,
        surface=build_dataclass(SurfaceParams, data.get("environment", {}), "environment"),
        sensor=build_dataclass(ForceSensorParams, data.get("sensor", {}), "sensor"),
        reference=build_dataclass(Reference, data["reference"], "reference"),
        controller_type=kind,
        controller=controller,
        setpoint=setpoint,
        target=target,
        proximity=proximity,
        supervisor=supervisor,
        faults=build_dataclass(FaultParams, data.get("faults", {}), "faults"),
        sweep=sweep,
        data=data,
    )


def load(name_or_path: str, overrides: list[str] | tuple[str, ...] = ()) -> Scenario:
    """A built-in scenario by name, or a TOML file by path, with ``KEY=VALUE`` overrides."""
    data = _read(name_or_path)
    for text in overrides:
        path, value = parse_override(text)
        _apply(data, path, value)
    return _validate(data, name_or_path)


def with_value(scenario: Scenario, key: str, value: Any) -> Scenario:
    """A copy of ``scenario`` with one dotted key set (and no sweep): one case of a sweep."""
    data = copy.deepcopy(scenario.data)
    data.pop("sweep", None)
    _apply(data, key.split("."), value)
    return _validate(data, scenario.name)
