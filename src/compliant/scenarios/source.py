"""Where scenario and campaign files come from, and ``KEY=VALUE`` overrides of their data.

Built-ins live in a package's ``data/`` folder and are found by name; anything else is
a path. Both are read here, once, for scenarios and campaigns alike.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from .coerce import ScenarioError

__all__ = ["builtin_names", "builtin_text", "parse_override", "read", "set_key"]

SCENARIOS = "compliant.scenarios"


def builtin_names(package: str = SCENARIOS) -> list[str]:
    """The names of the TOML files shipped in ``package``'s ``data/`` folder."""
    root = resources.files(package) / "data"
    return sorted(p.name[: -len(".toml")] for p in root.iterdir() if p.name.endswith(".toml"))


def _parse(text: str, where: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: invalid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{where}: invalid TOML: nested too deeply") from None
    except ValueError as exc:  # an integer of thousands of digits, say
        raise ScenarioError(f"{where}: invalid TOML: {exc}") from None


def builtin_text(name: str, package: str = SCENARIOS) -> str:
    """The TOML text of the built-in ``name`` of ``package``, as shipped."""
    return (resources.files(package) / "data" / f"{name}.toml").read_text("utf-8")


def read(name_or_path: str, package: str = SCENARIOS, kind: str = "scenario") -> dict[str, Any]:
    """The table of a built-in (by name) or of a TOML file (by path)."""
    if name_or_path in builtin_names(package):
        return _parse(builtin_text(name_or_path, package), f"built-in {kind} {name_or_path!r}")
    path = Path(name_or_path)
    if not path.is_file():
        known = ", ".join(builtin_names(package))
        raise ScenarioError(f"unknown {kind} {name_or_path!r}: not a built-in ({known}) nor a file")
    try:
        text = path.read_text("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    return _parse(text, str(path))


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
        parsed = _parse(f"v = {value.strip()}", f"--set {key.strip()}")["v"]
    except ScenarioError:
        parsed = value.strip()
    return [part.strip() for part in path], parsed


def set_key(data: dict[str, Any], key: str | list[str], value: Any) -> None:
    """Set the dotted ``key`` of ``data`` (tables created as needed) to ``value``."""
    path = key.split(".") if isinstance(key, str) else key
    table = data
    for i, part in enumerate(path[:-1]):
        table = table.setdefault(part, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"{'.'.join(path)}: {'.'.join(path[: i + 1])} is not a table")
    table[path[-1]] = value
