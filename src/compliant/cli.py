"""``compliant``: the command line. Parses, calls the layers below, prints.

Exit status: 0 on success; 2 on bad input, with a one-line message naming what is wrong;
1 on internal failure (or a simulated loop that diverged).
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from .scenarios import ScenarioError, builtin_names, load, run_cases
from .sim import SimulationDivergedError

__all__ = ["main"]


def _user_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Turn a user mistake into one line on stderr and exit status 2 (no traceback)."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except (ScenarioError, ValueError, OSError) as exc:
            click.echo(f"error: {exc}", err=True)
            sys.exit(2)
        except SimulationDivergedError as exc:
            click.echo(f"error: {exc}", err=True)
            sys.exit(1)

    return wrapper


@click.group()
@click.version_option(package_name="compliant")
def cli() -> None:
    """Adaptive force control in compliant motion (after H. Seraji)."""


@cli.command("list")
def list_scenarios() -> None:
    """Show the built-in scenarios."""
    from rich.console import Console
    from rich.table import Table

    table = Table("scenario", "controller", "description")
    for name in builtin_names():
        scenario = load(name)
        table.add_row(name, scenario.controller_type, scenario.description)
    Console().print(table)


@cli.command("run")
@click.argument("scenario")
@click.option("--out", "out", required=True, type=click.Path(path_type=Path), help="Output folder.")
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a scenario field (dotted key), e.g. controller.k_i=0.2.",
)
@click.option("--plot/--no-plot", default=True, help="Write figure.png (default: yes).")
@_user_errors
def run_command(scenario: str, out: Path, overrides: tuple[str, ...], plot: bool) -> None:
    """Run SCENARIO (a built-in name or a TOML file) and write its files to --out."""
    from .report.figures import plot_run
    from .report.outputs import prepare_out, write_atomic, write_cases, write_json

    loaded = load(scenario, overrides)
    folder = prepare_out(out)
    cases = run_cases(loaded)
    key = loaded.sweep[0] if loaded.sweep else None
    write_cases(folder, cases, key)
    if key is None:
        summary: dict[str, Any] = cases[0].result.summary()
    else:
        summary = {
            "scenario": loaded.name,
            "sweep": key,
            "cases": [{key: c.value, **c.result.summary()} for c in cases],
        }
    write_json(folder / "summary.json", summary)
    if plot:
        for case in cases:
            suffix = "" if key is None else f"-{key.split('.')[-1]}={case.value:g}"
            title = f"{loaded.name}{suffix}: {loaded.description}"
            draw = functools.partial(plot_run, case.result, title=title)
            write_atomic(folder / f"figure{suffix}.png", draw)
    click.echo(f"wrote {folder}/timeseries.csv and summary.json")


@cli.command("reproduce")
@click.option(
    "--out",
    "out",
    default="out/reproduce",
    show_default=True,
    type=click.Path(path_type=Path),
    help="Output folder.",
)
@_user_errors
def reproduce_command(out: Path) -> None:
    """Run the paper's Section 6 study and write Figures 16-17 and the claim table."""
    from rich.console import Console
    from rich.table import Table

    from .report import reproduce

    report = reproduce(out)
    table = Table("§", "claim", "paper", "this model", "holds", title="Section 6, claim by claim")
    for c in report["claims"]:
        table.add_row(c.section, c.claim, c.paper, c.ours, "yes" if c.holds else "[red]no[/red]")
    console = Console(width=max(Console().width, 120))
    console.print(table)
    rms = ", ".join(f"k_e = {k}: {v:.3f} lb" for k, v in report["adaptive_pid_rms"].items())
    console.print(f"adaptive PID, RMS of e - e_m: {rms}")
    console.print(f"figures and data in {out}/")


def main() -> None:
    """Console-script entry point."""
    cli()


if __name__ == "__main__":  # pragma: no cover
    main()
