"""Campaign files (TOML): controllers on base scenarios, and the axes to vary.

::

    name = "paper-uniformity"
    duration = 30.0                 # optional: overrides every base scenario's
    chunk_size = 100                # runs per chunk (the unit of work and of resumption)

    [axes."environment.k_en"]       # any scenario field, by its dotted key
    log = [1.0, 1.0e5, 200]         # or linear = [lo, hi, n], or values = [...]

    [design]
    kind = "grid"                   # or "random": `samples` draws (seeded) within the axes

    [[controllers]]
    name = "adaptive PI"
    scenario = "paper-6.1"          # a built-in or a file
    set = ["environment.changes=[]"]

Every run is one controller with one point of the design; its scenario is the base with
the controller's ``set`` and the point's values applied, and validated as any scenario.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..scenarios import Scenario, ScenarioError, load
from ..scenarios.coerce import show
from ..scenarios.source import builtin_names, read

CAMPAIGNS = "compliant.campaign"

__all__ = ["Campaign", "Controller", "builtin_campaigns", "load_campaign"]


@dataclass(frozen=True)
class Controller:
    """One controller of a campaign: a name, a base scenario and its overrides."""

    name: str
    scenario: str
    overrides: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class Campaign:
    """A validated campaign: its controllers and the design's points (a table: a column
    per axis, a row per point; columns, so that a million points stay a few arrays)."""

    name: str
    description: str
    duration: float | None
    chunk_size: int
    controllers: tuple[Controller, ...]
    axes: tuple[str, ...]
    points: pd.DataFrame

    def runs(self) -> pd.DataFrame:
        """Every run, a row: ``run`` index, ``controller`` and the varied values, each
        controller's runs in the points' order, one controller after the other."""
        frames = [self.points.assign(controller=c.name) for c in self.controllers]
        out = pd.concat(frames, ignore_index=True)
        out["run"] = np.arange(len(out))
        return out[["run", "controller", *self.axes]]

    def base(self, controller: str) -> Scenario:
        """The scenario of ``controller`` before a point's values: its base scenario with
        its ``set`` overrides and the campaign's ``duration``."""
        c = next(c for c in self.controllers if c.name == controller)
        extra = [f"duration={self.duration!r}"] if self.duration is not None else []
        return load(c.scenario, [*c.overrides, *extra])


def builtin_campaigns() -> list[str]:
    """The campaigns shipped with the package."""
    return builtin_names(CAMPAIGNS)


def _axis_values(
    key: str, table: Any, design: str, samples: int, rng: np.random.Generator
) -> np.ndarray:
    if not isinstance(table, dict) or len(table) != 1:
        raise ScenarioError(
            f"axes.{key}: expected one of log = [lo, hi, n], linear = [...], values = [...]"
        )
    ((kind, spec),) = table.items()
    if kind == "values":
        if not isinstance(spec, list) or not spec:
            raise ScenarioError(f"axes.{key}.values: expected a non-empty array")
        return np.asarray(spec) if design == "grid" else rng.choice(np.asarray(spec), samples)
    if kind not in ("log", "linear") or not isinstance(spec, list) or len(spec) != 3:
        raise ScenarioError(f"axes.{key}: expected log = [lo, hi, n] or linear = [lo, hi, n]")
    lo, hi, n = spec
    numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in (lo, hi))
    if not (_integer(n) and n >= 1 and numbers and all(math.isfinite(v) for v in (lo, hi))):
        raise ScenarioError(f"axes.{key}.{kind}: lo, hi must be numbers and n an integer >= 1")
    if design == "grid":
        _check_size(n, f"axes.{key}.{kind}: {n:,} values")
    if kind == "log" and not (lo > 0 and hi > 0):
        raise ScenarioError(f"axes.{key}.log: the bounds must be > 0")
    if design == "grid":
        return np.geomspace(lo, hi, n) if kind == "log" else np.linspace(lo, hi, n)
    u = rng.random(samples)
    return (
        np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo))) if kind == "log" else lo + u * (hi - lo)
    )


#: The most points a campaign may have (100 times the million-run benchmark).
MAX_POINTS = 10**8

#: The columns of a campaign's table of runs and results that no axis may take.
RESERVED = ("run", "controller")


def _check_size(points: int, what: str) -> None:
    """Refuse a design of more than ``MAX_POINTS`` points before anything is allocated."""
    if points > MAX_POINTS:
        raise ScenarioError(
            f"{what}: more than a campaign holds ({MAX_POINTS:,} points); split it into "
            f"campaigns or draw fewer"
        )


def _integer(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def load_campaign(name_or_path: str) -> Campaign:
    """A built-in campaign by name, or a campaign TOML file by path."""
    data = read(name_or_path, CAMPAIGNS, "campaign")
    allowed = {"name", "description", "duration", "chunk_size", "axes", "design", "controllers"}
    for key in data:
        if key not in allowed:
            raise ScenarioError(f"{key}: unknown key (allowed: {', '.join(sorted(allowed))})")
    design = data.get("design", {})
    if not isinstance(design, dict):
        raise ScenarioError(f"design: expected a table (kind, samples, seed), got {show(design)}")
    for key in design:
        if key not in ("kind", "samples", "seed"):
            raise ScenarioError(f"design.{key}: unknown key (allowed: kind, samples, seed)")
    kind = design.get("kind", "grid")
    if kind not in ("grid", "random"):
        raise ScenarioError(f"design.kind: expected 'grid' or 'random', got {show(kind)}")
    samples = design.get("samples", 0)
    if kind == "random" and not (_integer(samples) and samples >= 1):
        raise ScenarioError("design.samples: a random design needs an integer >= 1")
    if kind == "random":
        _check_size(samples, f"design.samples: {samples:,} draws")
    seed = design.get("seed", 0)
    if not (_integer(seed) and seed >= 0):
        raise ScenarioError(f"design.seed: expected an integer >= 0, got {show(seed)}")
    rng = np.random.default_rng(seed)
    axes = data.get("axes", {})
    if not isinstance(axes, dict) or not axes:
        raise ScenarioError("axes: a campaign needs at least one axis to vary")
    for key in axes:
        if key in RESERVED:
            raise ScenarioError(
                f"axes.{key}: {' and '.join(RESERVED)} name the results' own columns; an axis "
                f"is a scenario field by its dotted key (environment.k_en, controller.k_i, ...)"
            )
    values = {key: _axis_values(key, table, kind, samples, rng) for key, table in axes.items()}
    if kind == "grid":
        _check_size(
            math.prod(len(v) for v in values.values()),
            f"axes: a grid of {' x '.join(f'{len(v):,}' for v in values.values())} points",
        )
        mesh = np.meshgrid(*values.values(), indexing="ij")
        points = pd.DataFrame({key: m.ravel() for key, m in zip(values, mesh, strict=True)})
    else:
        points = pd.DataFrame(values)
    controllers: list[Controller] = []
    tables = data.get("controllers", [])
    if not isinstance(tables, list):
        raise ScenarioError(f"controllers: expected [[controllers]] tables, got {show(tables)}")
    for i, table in enumerate(tables):
        if not isinstance(table, dict) or "name" not in table or "scenario" not in table:
            raise ScenarioError(f"controllers[{i}]: needs a name and a scenario")
        overrides = table.get("set", [])
        if not (isinstance(overrides, list) and all(isinstance(o, str) for o in overrides)):
            raise ScenarioError(f"controllers[{i}].set: expected an array of 'KEY=VALUE' strings")
        c = Controller(str(table["name"]), str(table["scenario"]), tuple(overrides))
        if any(other.name == c.name for other in controllers):
            raise ScenarioError(f"controllers[{i}]: the name {c.name!r} is used twice")
        if load(c.scenario, list(c.overrides)).sweep is not None:  # fail now, not in a worker
            raise ScenarioError(
                f"controllers[{i}]: its scenario has a [sweep], which a campaign does not run "
                f"(its axes are what it varies): make the sweep an axis"
            )
        controllers.append(c)
    if not controllers:
        raise ScenarioError("controllers: a campaign needs at least one controller")
    duration = data.get("duration")
    if duration is not None and not (
        isinstance(duration, int | float)
        and not isinstance(duration, bool)
        and math.isfinite(duration)
        and duration > 0
    ):
        raise ScenarioError(f"duration: expected a number > 0, got {show(duration)}")
    chunk = data.get("chunk_size", 100)
    if not (_integer(chunk) and chunk >= 1):
        raise ScenarioError(f"chunk_size: expected an integer >= 1, got {show(chunk)}")
    return Campaign(
        str(data.get("name", name_or_path)),
        str(data.get("description", "")),
        None if duration is None else float(duration),
        chunk,
        tuple(controllers),
        tuple(values),
        points,
    )
