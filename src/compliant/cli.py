"""``compliant``: the command line. Parses, calls the layers below, prints.

Exit status: 0 on success; 2 on bad input, with a one-line message naming what is wrong;
1 on internal failure (or a simulated loop that diverged).
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from .scenarios import ScenarioError, builtin_names, load, run_cases, summarize
from .scenarios.conditioning import AMPLIFICATION_LIMIT, conditioning
from .scenarios.runner import case_scenarios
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


class _Folder(click.ParamType):
    """A folder to write into: a path, never the empty string (the current folder)."""

    name = "folder"

    def convert(self, value: Any, param: Any, ctx: Any) -> Path:
        if isinstance(value, Path):
            return value
        if not str(value).strip():
            self.fail("give a folder (an empty path would write into the current one)")
        return Path(value)


FOLDER = _Folder()


def _logs(view_help: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """The options ``--mcap``, ``--view [live|save|foxglove]`` and ``--port`` (docs/logs.md)."""

    def add(func: Callable[..., Any]) -> Callable[..., Any]:
        func = click.option(
            "--port",
            type=click.IntRange(0, 65535),
            default=8765,
            help="The Foxglove server's port on 127.0.0.1 (--view foxglove; 0: any free one).",
        )(func)
        func = click.option(
            "--view",
            type=click.Choice(["live", "save", "foxglove"]),
            default=None,
            is_flag=False,
            flag_value="live",
            help=view_help,
        )(func)
        help_mcap = (
            "Also write run.mcap: ROS 2 messages in SI units (ros2, the default: ros2 bag, "
            "rosbags, Foxglove), or JSON in the scenario's units (json)."
        )
        return click.option(
            "--mcap",
            "mcap",
            type=click.Choice(["ros2", "json"]),
            default=None,
            is_flag=False,
            flag_value="ros2",
            help=help_mcap,
        )(func)

    return add


@click.group()
@click.version_option(package_name="compliant")
def cli() -> None:
    """Adaptive force control in compliant motion (after H. Seraji)."""


@cli.command("list")
def list_scenarios() -> None:
    """Show the built-in scenarios and campaigns."""
    from rich.console import Console
    from rich.table import Table

    from .campaign import builtin_campaigns, load_campaign

    table = Table("scenario", "controller", "description", title="scenarios (compliant run)")
    for name in builtin_names():
        scenario = load(name)
        table.add_row(name, scenario.controller_type, scenario.description)
    console = Console()
    console.print(table)
    table = Table("campaign", "runs", "description", title="campaigns (compliant campaign)")
    for name in builtin_campaigns():
        spec = load_campaign(name)
        table.add_row(name, f"{len(spec.runs()):,}", spec.description)
    console.print(table)


@cli.command("show")
@click.argument("name")
@_user_errors
def show_command(name: str) -> None:
    """Print a built-in scenario or campaign as TOML, to copy and edit."""
    from .campaign import builtin_campaigns
    from .scenarios.source import builtin_text

    if name in builtin_names():
        click.echo(builtin_text(name), nl=False)
    elif name in builtin_campaigns():
        click.echo(builtin_text(name, "compliant.campaign"), nl=False)
    else:
        known = ", ".join([*builtin_names(), *builtin_campaigns()])
        raise ScenarioError(f"show: no built-in scenario or campaign {name!r} (one of {known})")


@cli.command("run")
@click.argument("scenario")
@click.option("--out", "out", required=True, type=FOLDER, help="Output folder.")
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a scenario field (dotted key), e.g. controller.k_i=0.2.",
)
@click.option("--plot/--no-plot", default=True, help="Write figure.png (default: yes).")
@click.option(
    "--check-conditioning",
    "check",
    is_flag=True,
    help="Run again with the stiffness and setpoint changed by 1e-12 relative; report how "
    "far the force moves (exit 1 if the result depends on rounding).",
)
@_logs(
    "Show the run in a Rerun viewer (live), write run.rrd (save), or serve it to Foxglove "
    "on ws://127.0.0.1:PORT until Ctrl-C (foxglove). Extra: view."
)
@_user_errors
def run_command(
    scenario: str,
    out: Path,
    overrides: tuple[str, ...],
    plot: bool,
    check: bool,
    mcap: str | None,
    view: str | None,
    port: int,
) -> None:
    """Run SCENARIO (a built-in name or a TOML file) and write its files to --out (a robot
    scenario: on the project's arm model, as compliant robot --robot arm)."""
    from .report.figures import plot_proximity, plot_run
    from .report.labels import describe
    from .report.outputs import claim, write_atomic, write_cases, write_json
    from .report.progress import reporting

    if view is not None:
        _require_view(view)  # refused before the run, not after it
    loaded = load(scenario, overrides)
    if view == "foxglove" and loaded.sweep:
        raise ValueError(
            "--view foxglove serves one run, not a sweep (--mcap writes a file a case)"
        )
    if loaded.robot is not None:
        if check:
            raise ScenarioError(
                f"--check-conditioning: {loaded.name} is a robot scenario (the check is the "
                f"simulated plants'); run it without"
            )
        _on_robot(loaded, "arm", "", out, False, None, mcap, view, plot=plot, port=port)
        return
    claim(out, "run", now=False)  # a bad --out is refused before the run
    durations = [case.duration for _, case in case_scenarios(loaded)]
    before = [sum(durations[:i]) for i in range(len(durations))]
    with reporting(loaded.name, sum(durations), "s simulated") as at:
        cases = run_cases(loaded, lambda case, t: at(before[case] + t))
    key = loaded.sweep[0] if loaded.sweep else None
    summary = summarize(loaded, cases)
    checks = [conditioning(c.scenario, base=c.result) for c in cases] if check else []
    folder = claim(out, "run")  # computed: the folder is this run's from here on
    write_cases(folder, cases, key)
    if checks:
        if key is None:
            summary["conditioning"] = checks[0]
        else:
            for entry, checked in zip(summary["cases"], checks, strict=True):
                entry["conditioning"] = checked
    write_json(folder / "summary.json", summary)
    suffixes = _suffixes(key, cases)
    if mcap:
        from .report.mcap_log import mcap_writer

        for case, suffix in zip(cases, suffixes, strict=True):
            write = functools.partial(
                mcap_writer(mcap),
                result=case.result,
                scenario=case.scenario.data,
                summary=case.result.summary(),
            )
            write_atomic(folder / f"run{suffix}.mcap", write)
    drawn = True
    if plot:
        for case, suffix in zip(cases, suffixes, strict=True):
            title = f"{loaded.name}{suffix}: {describe(case.scenario)}"
            draw = functools.partial(plot_run, case.result, title=title)
            drawn &= _drawn(folder / f"figure{suffix}.png", draw)
            if loaded.proximity is not None:
                margin = loaded.proximity.object.margin
                draw = functools.partial(plot_proximity, case.result, title=title, margin=margin)
                drawn &= _drawn(folder / f"proximity{suffix}.png", draw)
    click.echo(f"wrote {folder}/timeseries.csv and summary.json")
    if view == "foxglove":
        _serve_foxglove(cases, suffixes, port)
    elif view is not None:
        _view(folder, cases, suffixes, live=view == "live")
    verdicts = [summary["verdict"]] if key is None else [c["verdict"] for c in summary["cases"]]
    for case, v in zip(cases, verdicts, strict=True):
        label = "" if key is None else f"{key} = {case.value}: "
        click.echo(f"verdict: {label}{_verdict_line(v)}")
    for case, c in zip(cases, checks, strict=False):
        label = "" if key is None else f"{key} = {case.value}: "
        click.echo(f"conditioning: {label}{_conditioning_line(c, loaded.units)}")
    if not all(v["ok"] for v in verdicts) or not all(c["well_conditioned"] for c in checks):
        sys.exit(1)
    if not drawn:
        sys.exit(1)  # an internal failure, said above: not the user's input


def _drawn(path: Path, draw: Callable[[Path], Any]) -> bool:
    """Write a figure; where drawing it fails (the program's fault, not the input's), say
    so in one line and go on: the run's other files are written all the same."""
    from .report.outputs import write_atomic

    try:
        write_atomic(path, draw)
    except Exception as exc:  # a figure's failure is never the user's bad input
        click.echo(f"warning: {path.name} not drawn ({type(exc).__name__}: {exc})", err=True)
        return False
    return True


def _conditioning_line(c: dict[str, Any], units: str) -> str:
    """One line for a conditioning check."""
    force = units.split(",")[-1].strip() or "force units"
    judged = (
        "well-conditioned"
        if c["well_conditioned"]
        else f"ILL-CONDITIONED (above {AMPLIFICATION_LIMIT:g}: the result depends on rounding)"
    )
    return (
        f"a {c['perturbation']:g} relative change of the stiffness and setpoint moves F by at "
        f"most {c['max_dF']:.3g} {force} (t = {c['t']:.4g} s), {c['amplification']:.3g} times "
        f"the change: {judged}"
    )


def _require_view(view: str = "live") -> None:
    """Refuse ``--view`` in one line without the optional extra (before anything runs)."""
    try:
        if view == "foxglove":
            import foxglove  # noqa: F401
        else:
            import rerun  # noqa: F401
    except ImportError:
        raise ValueError("--view needs the optional extra: pip install 'compliant[view]'") from None


def _viewer(live: bool) -> bool:
    """Whether a Rerun viewer opens (``live`` asked and a display here); else run.rrd is
    saved, said so. Refused in one line without the optional extra."""
    _require_view()
    from .report.rerun_log import has_display

    if live and not has_display():
        click.echo("no display here: saving run.rrd instead (open it with: rerun run.rrd)")
        return False
    return live


def _suffixes(key: str | None, cases: list[Any]) -> list[str]:
    """Each case's file-name suffix, ``-k_en=100``: its value as printed (``:g`` for a
    number), in full (``repr``) where two values print alike, so that no two cases share
    a file. Empty for a run without a sweep."""
    if key is None:
        return [""] * len(cases)
    name = key.split(".")[-1]

    def short(value: Any) -> str:
        return f"{value:g}" if isinstance(value, int | float) else str(value)

    shown = [short(c.value) for c in cases]
    if len(set(shown)) < len(shown):
        shown = [repr(c.value) for c in cases]
    return [f"-{name}={v}" for v in shown]


def _view(folder: Path, cases: list[Any], suffixes: list[str], *, live: bool) -> None:
    """The runs in Rerun: a viewer where a display exists, else run.rrd, said so."""
    from .report.rerun_log import log_run

    live = _viewer(live)
    for case, suffix in zip(cases, suffixes, strict=True):
        path = None if live else folder / f"run{suffix}.rrd"
        log_run(case.result, save=path, name=f"{case.scenario.name}{suffix}").disconnect()
        if path is not None:
            click.echo(f"wrote {path}")


def _stream(folder: Path, loaded: Any, view: str, port: int) -> Any:
    """A stream for a run while it runs: to Foxglove's clients on ``port``, or to Rerun
    (a viewer where a display exists, else ``folder/run.rrd``, said so)."""
    if view == "foxglove":
        _require_view(view)
        from .report.foxglove_view import Stream as Served

        served = Served(port, units=loaded.units, task_frame=loaded.robot.frame.tolist())
        click.echo(f"Foxglove: ws://127.0.0.1:{served.port()} (live, while the task runs)")
        return served
    from .report.rerun_log import Stream

    live = view == "live"
    return Stream(save=None if _viewer(live) else folder / "run.rrd", name=loaded.name)


def _serve_foxglove(cases: list[Any], suffixes: list[str], port: int) -> None:
    """Serve the run to Foxglove's clients on ``port`` until Ctrl-C or SIGTERM."""
    import signal
    import threading

    from .report.foxglove_view import serve_run

    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    server = serve_run(cases[0].result, port, stop)
    click.echo(
        f"Foxglove: ws://127.0.0.1:{server.port} (each subscriber gets the run; Ctrl-C stops)"
    )
    sys.stdout.flush()
    stop.wait()


def _verdict_line(v: dict[str, Any]) -> str:
    """One line for a run's verdict (the criteria are in summary.json)."""
    if v.get("pressed") is False:
        return "NOT PRESSED: the task ended before its force phase (the fault above)"
    if not v["sane"]:
        return "NONSENSICAL: " + "; ".join(p for p in v["problems"] if "nonsensical" in p)
    if v["problems"] and v["problems"][0].startswith("diverged: "):
        return "UNSTABLE, " + v["problems"][0]
    if v["faulted"]:
        return "stopped by the supervisor" + ("" if v["stable"] else " (unstable before it)")
    if v["stable"] is False:
        return "UNSTABLE (the force oscillates, diverges or is lost)"
    if v.get("reached") is False:
        said = "stable" if v["stable"] else "undecided"
        return f"{said}, but NOT REACHED: the force ends more than 5% from its setpoint"
    if v["stable"] is None:
        return "undecided: the run ends in a transient (run it longer)"
    return "stable, reached" if v.get("reached") else "stable"


@cli.command("robot")
@click.argument("words", nargs=-1, required=True, metavar="[identify-load] SCENARIO")
@click.option(
    "--robot",
    "kind",
    type=click.Choice(["franka", "ur", "arm"]),
    required=True,
    help="The robot (arm: the project's 7-DOF arm model, in process, no --host).",
)
@click.option("--host", default=None, help="The robot's address (the simulator: 127.0.0.1).")
@click.option("--out", "out", required=True, type=FOLDER, help="Output folder.")
@click.option("--dry-run", is_flag=True, help="Connect, read, compute and log; send nothing.")
@click.option(
    "--realtime",
    type=click.Choice(["enforce", "ignore"]),
    default=None,
    help="libfranka's real-time kernel check (default: ignore on 127.0.0.1, else enforce).",
)
@click.option(
    "--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a scenario field."
)
@_logs(
    "Stream the run while it runs to a Rerun viewer (live), to run.rrd (save), or to "
    "Foxglove on ws://127.0.0.1:PORT (foxglove). Extra: view."
)
@_user_errors
def robot_command(
    words: tuple[str, ...],
    kind: str,
    host: str | None,
    out: Path,
    dry_run: bool,
    realtime: str | None,
    overrides: tuple[str, ...],
    mcap: str | None,
    view: str | None,
    port: int,
) -> None:
    """Run SCENARIO's force task on a robot; write its files to --out. With identify-load:
    turn the tool through static poses in free space, identify its load and the sensor's
    bias, and write --out/load.json (for the scenario's robot.payload)."""
    identify = words[0] == "identify-load"
    if len(words) != 1 + identify:
        raise click.UsageError("give SCENARIO, or identify-load SCENARIO")
    loaded = load(words[-1], overrides)
    if loaded.robot is None:
        raise ScenarioError(f"{loaded.name}: not a robot scenario (it has no [robot])")
    if (host is None) != (kind == "arm"):
        raise ValueError(
            "--robot arm runs in process and takes no --host"
            if kind == "arm"
            else f"--robot {kind} needs --host (the simulator: 127.0.0.1)"
        )
    if identify:
        if dry_run or mcap or view:
            raise ValueError("identify-load: moves the tool; it takes no --dry-run, --mcap, --view")
        _identify_load(loaded, kind, host or "", out, realtime)
        return
    _on_robot(loaded, kind, host or "", out, dry_run, realtime, mcap, view, port=port)


def _identify_load(loaded: Any, kind: str, host: str, out: Path, realtime: str | None) -> None:
    """``compliant robot identify-load``: the load identified on ``kind``, written to
    ``out/load.json``; exit 1 if the check's force exceeds the contact force."""
    import numpy as np

    from .report.outputs import claim
    from .robot.loop import RobotError
    from .robot.payload import LoadMotion, identify_load

    claim(out, "load", now=False)
    if realtime is None:
        realtime = "ignore" if host in ("127.0.0.1", "localhost") else "enforce"
    robot = _robot(kind, host, realtime, False, loaded)
    motion = LoadMotion()
    try:
        found = identify_load(robot, motion, np.array(loaded.robot.gravity))
    except RobotError as exc:
        click.echo(f"identify-load: the robot failed: {exc} (nothing written)", err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        click.echo("identify-load: interrupted, the tool held where it was (nothing written)")
        sys.exit(1)
    p, fig = found.payload, found.figures
    folder = claim(out, "load")
    p.save(folder / "load.json", fit=fig, check_force_max_N=found.check_force_max)
    com = ", ".join(f"{1e3 * v:.1f}" for v in p.com)
    bias_f = ", ".join(f"{v:.3g}" for v in p.bias[:3])
    bias_t = ", ".join(f"{v:.3g}" for v in p.bias[3:])
    click.echo(
        f"load: {p.mass:.3f} kg at ({com}) mm from the tool centre point (tool frame), "
        f"from {len(found.readings)} poses; bias ({bias_f}) N, ({bias_t}) N m; "
        f"fit rms {fig['rms_force_N']:.2g} N, {fig['rms_moment_Nm']:.2g} N m"
    )
    limit = loaded.robot.contact_force
    click.echo(
        f"check: at rest every {motion.check / 6:g} degrees of a {motion.check:g}-degree turn, "
        f"the load removed: force at most {found.check_force_max:.3g} N (contact_force "
        f"{limit:g} N; {fig['check_moving_max_N']:.3g} N while turning)"
    )
    click.echo(
        f'wrote {folder}/load.json: name it in the scenario, robot.payload = "{folder}/load.json"'
    )
    if not found.check_force_max <= limit:
        sys.exit(1)  # the load removed still reads as a contact


def _on_robot(
    loaded: Any,
    kind: str,
    host: str,
    out: Path,
    dry_run: bool,
    realtime: str | None,
    mcap: str | None,
    view: str | None,
    *,
    plot: bool = True,
    port: int = 8765,
) -> None:
    """A robot scenario's task on ``kind`` (``compliant robot``; ``compliant run`` on the
    arm model): its files written to ``out``, a figure of its path (unless not ``plot``),
    the exit status."""
    from .control import ControlStage
    from .report.outputs import claim, write_atomic, write_json
    from .robot.loop import RobotError, run_robot
    from .scenarios import build_compensator
    from .sim import Result

    claim(out, "run", now=False)
    if realtime is None:
        realtime = "ignore" if host in ("127.0.0.1", "localhost") else "enforce"
    robot = _robot(kind, host, realtime, dry_run, loaded)
    stage = ControlStage(build_compensator(loaded), loaded.supervisor)
    folder = claim(out, "run")
    stream = None if view is None else _stream(folder, loaded, view, port)
    phases = ["taring", "approaching", "pressing", "retracting"]

    def observe(row: dict[str, float]) -> None:
        if phases and row["phase"] >= 4 - len(phases):  # say each phase as it begins
            click.echo(f"{phases.pop(0)} at {row['t']:.3f} s", nl=True)
            sys.stdout.flush()
        if stream is not None:
            stream(row)

    try:
        result = run_robot(loaded, robot, stage, observer=observe)
    except RobotError as exc:  # before the task's first sample: nothing to keep
        click.echo(f"error: the robot failed before the task began: {exc}", err=True)
        sys.exit(1)
    except KeyboardInterrupt:  # before the task's first sample (the elbow's swivel)
        click.echo("interrupted before the task began: the arm holds where it was")
        sys.exit(1)
    if stream is not None:
        stream.close(result.meta["faults"])
    write_atomic(folder / "timeseries.csv", result.to_csv)
    summary: dict[str, Any] = result.summary() | {"dry_run": dry_run, "host": host}
    force = result.columns["phase"] == 2
    if result.meta.get("dwell_from") is not None:  # a path: its dwell, not its transitions
        force &= result.columns["t"] >= result.meta["dwell_from"]
    if force.sum() > 1:  # the verdict judges the force phase, not the approach or retract
        pressed = Result({k: v[force] for k, v in result.columns.items()}, result.meta)
        summary["verdict"] = pressed.summary()["verdict"]
        summary["stable"] = summary["verdict"]["stable"]
    else:  # the task ended before its force phase: nothing to judge
        summary["verdict"] = {"ok": False, "pressed": False, "stable": None}
        summary["stable"] = None
    write_json(folder / "summary.json", summary)
    drawn = True
    if loaded.path is not None and plot:
        from .report.figures import plot_wipe
        from .robot.path import Path as Walked

        title = f"{loaded.name} on {kind}: {loaded.description}"
        walked = Walked.of(loaded.path)
        draw = functools.partial(plot_wipe, result, loaded.surface, walked, title=title)
        drawn = _drawn(folder / "wipe.png", draw)
    if mcap:
        from .report.mcap_log import mcap_writer

        write = functools.partial(
            mcap_writer(mcap), result=result, scenario=loaded.data, summary=summary
        )
        write_atomic(folder / "run.mcap", write)
    timing = result.meta["timing"]
    click.echo(f"wrote {folder}/timeseries.csv and summary.json ({result.meta['ending']})")
    click.echo(
        f"period: median {timing['period_median_ms']:.3f} ms, p99 {timing['period_p99_ms']:.3f}"
        f" ms, max {timing['period_max_ms']:.3f} ms, {timing['deadline_misses']} misses"
    )
    for fault in result.meta["faults"]:
        click.echo(f"fault at {fault['t']:.3f} s: {fault['kind']}: {fault['detail']}")
    if loaded.path is not None:
        m = result.meta
        click.echo(
            f"path: {m['path_done']:.0%} done, force within 10% over {m['force_in_band']:.0%} "
            f"of it, peak {m['F_n_peak']:.3g} N, at most {m['d_lat_max'] * 1e3:.3g} mm off"
        )
    if "swivel_rad" in result.meta:
        m = result.meta
        peak = m["F_contact_peak"]
        did = "swivelled" if m["swivel_moved"] else "planned (not moved)"
        click.echo(
            f"elbow ({m['null_space']}): {did} {m['swivel_rad']:.3g} rad before the task, its "
            f"measure x{m['measure_ratio']:.3g}; the effective mass along the normal "
            f"{m['effective_mass_start']:.3g} -> {m['effective_mass']:.3g} kg (the robot's "
            f"model)" + ("" if peak is None else f"; first contact peak {peak:.3g} N")
        )
    if "M_t_peak" in result.meta:
        turn = ", ".join(f"{math.degrees(a):.3g}" for a in result.meta["theta_t_final"])
        click.echo(
            f"moments: the tool turned ({turn}) degrees about t1, t2; the largest moment "
            f"{result.meta['M_t_peak']:.3g} N m"
        )
    click.echo(f"verdict: {_verdict_line(summary['verdict'])}")
    if not summary["verdict"]["ok"] or result.meta["ending"] != "completed" or not drawn:
        sys.exit(1)  # the one rule of every command: the task not done as asked


def _robot(kind: str, host: str, realtime: str, dry_run: bool, scenario: Any) -> Any:
    """The robot interface of ``kind`` at ``host`` (its extra, or a one-line refusal)."""
    dt = scenario.dt
    task = scenario.robot
    if kind != "franka" and (task.null_space != "posture" or task.start_joints):
        field = "null_space" if task.null_space != "posture" else "start_joints"
        why = (
            "the UR has six joints and no null space"
            if kind == "ur"
            else "the arm model's is [arm] null_space, in an arm scenario"
        )
        raise ValueError(
            f"robot.{field}: only the Franka's elbow is planned and checked here ({why})"
        )
    try:
        if kind == "arm":
            if dry_run:
                raise ValueError("--dry-run: the arm model in process has nothing to protect")
            from .robot.arm_robot import ArmRobot

            return ArmRobot(scenario)
        if kind == "franka":
            from .robot.franka import Franka

            force = 0.0 if scenario.setpoint is None else float(scenario.setpoint.F_r)
            return Franka(host, realtime=realtime, dry_run=dry_run, task=task, force=force)
        from .robot.ur import UR

        return UR(host, frequency=1.0 / dt, dry_run=dry_run)
    except ImportError:
        raise ValueError(
            f"--robot {kind} needs the extra: pip install 'compliant[{kind}]'"
        ) from None


@cli.command("robot-sim")
@click.argument("kind", type=click.Choice(["franka", "ur"]))
@click.argument("scenario")
@click.option(
    "--freeze-wrench-after",
    type=float,
    default=math.inf,
    help="Fault injection: the wrench stops changing this many s after the first contact.",
)
@click.option(
    "--controller",
    type=click.Choice(["e-series", "cb3"]),
    default="e-series",
    help="ur: the controller it answers as (e-Series at 500 Hz, CB3 at 125 Hz).",
)
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a scenario field (give the client the same).",
)
@_user_errors
def robot_sim_command(
    kind: str,
    scenario: str,
    freeze_wrench_after: float,
    controller: str,
    overrides: tuple[str, ...],
) -> None:
    """Serve a simulated robot with SCENARIO's surface on 127.0.0.1 until stopped."""
    import signal
    import threading

    loaded = load(scenario, overrides)
    if loaded.robot is None:
        raise ScenarioError(f"{loaded.name}: not a robot scenario (it has no [robot])")
    try:
        if kind == "franka":
            from .robot.franka_sim import serve
        else:
            from .robot.ur_sim import serve
    except ImportError:
        raise ValueError(
            f"robot-sim {kind} needs the extra: pip install 'compliant[{kind}-sim]'"
        ) from None
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())

    def ready(host: str) -> None:
        robot = "a simulated Franka" if kind == "franka" else "an emulated UR controller"
        click.echo(f"serving {robot} with {loaded.name}'s surface on {host} (Ctrl-C stops)")

    options: dict[str, Any] = {"freeze_wrench_after": freeze_wrench_after}
    if kind == "ur":
        options["controller"] = controller
    serve(loaded, stop=stop, ready=ready, **options)


@cli.command("compare")
@click.argument("folders", nargs=-1, required=True, type=FOLDER)
@click.option("--out", "out", required=True, type=click.Path(dir_okay=False), help="PNG file.")
@click.option("--title", default="force from contact", help="The figure's title.")
@_user_errors
def compare_command(folders: tuple[Path, ...], out: str, title: str) -> None:
    """Draw the force of run FOLDERS (compliant run or robot) on one figure, in newtons."""
    from .report.figures import plot_compare
    from .report.outputs import write_atomic
    from .sim import Result

    runs = {}
    for folder in folders:
        csv, summary = folder / "timeseries.csv", folder / "summary.json"
        if not (csv.is_file() and summary.is_file()):
            raise ValueError(f"{folder}: not a run folder (no timeseries.csv and summary.json)")
        meta = _summary_of(summary)
        table = Result.read_csv(csv).columns
        if "sweep" not in meta:
            runs[folder.name] = Result(table, {"units": meta.get("units", "")})
            continue
        key = meta["sweep"]  # a sweep in long form: one run a case, each in its units
        if key not in table:
            raise ValueError(f"{folder}: a sweep over {key} whose timeseries.csv has no {key}")
        for case in meta.get("cases", []):
            rows = table[key] == case.get(key)
            columns = {k: v[rows] for k, v in table.items() if k != key}
            label = f"{folder.name}, {key.split('.')[-1]} = {case.get(key)}"
            runs[label] = Result(columns, {"units": case.get("units", "")})
    path = Path(out)
    write_atomic(path, functools.partial(plot_compare, runs, title=title))
    click.echo(f"wrote {path}")


@cli.command("campaign")
@click.argument("campaign")
@click.option("--out", "out", required=True, type=FOLDER, help="Output folder.")
@click.option(
    "--workers", type=int, default=None, help="Run on a local Dask cluster of N processes."
)
@click.option(
    "--scheduler", default=None, metavar="ADDRESS", help="Run on an existing Dask scheduler."
)
@_user_errors
def campaign_command(campaign: str, out: Path, workers: int | None, scheduler: str | None) -> None:
    """Run CAMPAIGN (built-in or file): results.parquet, figures and a summary in --out."""
    from .campaign import chunks_of, load_campaign, run_campaign, summarize
    from .campaign.figures import plot_metrics, plot_stability_map
    from .report.outputs import claim, write_json
    from .report.progress import reporting

    if workers is not None and workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    cores = os.cpu_count() or 1
    if workers is not None and workers > cores:  # one process a core: more only queue
        click.echo(f"--workers {workers}: this machine has {cores} cores; using {cores}", err=True)
        workers = cores
    spec = load_campaign(campaign)
    folder = claim(out, "campaign", now=False)  # made by the campaign, once it can run
    total = len(chunks_of(spec))
    done = (
        sum(1 for _ in (folder / "chunks").glob("*.parquet")) if (folder / "chunks").is_dir() else 0
    )
    with reporting(spec.name, total, "chunks") as at:
        at(done)
        count = itertools.count(done + 1)
        results = run_campaign(
            spec, folder, workers=workers, scheduler=scheduler, on_chunk=lambda _: at(next(count))
        )
    axis, units = spec.axes[0], spec.base(spec.controllers[0].name).units
    others = tuple(spec.axes[1:])
    drawn = True
    for name, plot in (("metrics.png", plot_metrics), ("stability.png", plot_stability_map)):
        draw = functools.partial(plot, results, axis, title=spec.name, units=units, others=others)
        drawn &= _drawn(folder / name, draw)
    write_json(folder / "summary.json", summarize(spec, results))
    click.echo(f"wrote {folder}/results.parquet ({len(results)} runs), metrics.png, stability.png")
    if not drawn:
        sys.exit(1)


@cli.command("convert")
@click.argument("folder", type=FOLDER)
@click.option(
    "--to",
    "to",
    type=click.Choice(["mcap", "mcap-json", "rosbag2"]),
    required=True,
    help="run.mcap of ROS 2 messages (mcap), of JSON (mcap-json), or a rosbag2 folder "
    "FOLDER/rosbag2 (ros2 bag play).",
)
@_user_errors
def convert_command(folder: Path, to: str) -> None:
    """Write FOLDER/run.mcap, or FOLDER/rosbag2, from a run folder's timeseries.csv and
    summary.json."""
    import tempfile

    from .report.mcap_log import mcap_writer
    from .report.outputs import write_atomic
    from .report.ros2_log import to_rosbag2
    from .sim import Result

    csv, summary_path = folder / "timeseries.csv", folder / "summary.json"
    if not csv.is_file():
        raise ValueError(f"{folder}: no timeseries.csv (a folder that compliant run wrote)")
    summary = _summary_of(summary_path) if summary_path.is_file() else {}
    if "sweep" in summary:
        raise ValueError(f"{folder}: a sweep; run it again with --mcap for one file a case")
    if to == "rosbag2" and (folder / "rosbag2").exists():
        raise ValueError(f"{folder}/rosbag2 exists: remove it first (nothing was written)")
    result = Result.read_csv(csv)
    result.meta.update(summary)
    write = functools.partial(
        mcap_writer("json" if to == "mcap-json" else "ros2"), result=result, summary=summary
    )
    if to != "rosbag2":
        write_atomic(folder / "run.mcap", write)
        click.echo(f"wrote {folder}/run.mcap")
        return
    with tempfile.TemporaryDirectory(dir=folder, prefix=".rosbag2.") as tmp:
        write(Path(tmp) / "run.mcap")
        to_rosbag2(Path(tmp) / "run.mcap", Path(tmp) / "rosbag2")
        (Path(tmp) / "rosbag2").rename(folder / "rosbag2")
    click.echo(f"wrote {folder}/rosbag2 (ros2 bag play {folder}/rosbag2)")


def _summary_of(path: Path) -> dict[str, Any]:
    """A run's summary.json, or a one-line refusal naming the file."""
    try:
        summary = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError):
        summary = None
    if not isinstance(summary, dict):
        raise ValueError(f"{path}: not a run's summary (a JSON object that compliant run wrote)")
    return summary


@cli.command("reproduce")
@click.option(
    "--out",
    "out",
    default="out/reproduce",
    show_default=True,
    type=FOLDER,
    help="Output folder.",
)
@_user_errors
def reproduce_command(out: Path) -> None:
    """Run the paper's Section 6 study and write Figures 16-17 and the claim table."""
    from rich.console import Console
    from rich.table import Table

    from .report.reproduce import reproduce

    report = reproduce(out)
    table = Table("§", "claim", "paper", "this model", "holds", title="Section 6, claim by claim")
    for c in report["claims"]:
        table.add_row(c.section, c.claim, c.paper, c.ours, "yes" if c.holds else "[red]no[/red]")
    console = Console(width=max(Console().width, 120))
    console.print(table)
    rms = ", ".join(f"k_e = {k}: {v:.3f} lb" for k, v in report["adaptive_pid_rms"].items())
    console.print(f"adaptive PID, RMS of e - e_m: {rms}")
    for plant, fit in report["identification"].items():
        console.print(
            f"open-loop identification (Section 6.1), {plant}: a = {fit['a']:.3f}, "
            f"forward gain b k_e/b' = {fit['forward_gain']:.2f} lb/in (paper: 10, 100)"
        )
    console.print(report["picture"])
    console.print(f"figures and data in {out}/")


#: The shortest period (s) the sampled analysis takes.
MIN_PERIOD = 1e-9


@cli.command("analyze")
@click.argument("scenario")
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a scenario field (dotted key).",
)
@click.option(
    "--period",
    type=float,
    default=None,
    help="Control period T of the sampled loop (default: the scenario's dt).",
)
@click.option(
    "--delay", type=int, default=0, show_default=True, help="Samples of delay in the sampled loop."
)
@click.option("--rigid", is_flag=True, help="The paper's servo model: b' = b (K_m -> inf).")
@click.option("--json", "as_json", is_flag=True, help="Print the figures as JSON.")
@click.option(
    "--plot",
    "plot_dir",
    type=FOLDER,
    default=None,
    help="Write rlocus.png and sampled-limit.png to this folder.",
)
@_user_errors
def analyze_command(
    scenario: str,
    overrides: tuple[str, ...],
    period: float | None,
    delay: int,
    rigid: bool,
    as_json: bool,
    plot_dir: Path | None,
) -> None:
    """Stability of SCENARIO's compensator: limits in k_e, poles, the paper's conditions."""
    from .analysis import linearise, stability_summary
    from .scenarios import analysis_subject

    if period is not None and not (math.isfinite(period) and period >= MIN_PERIOD):
        raise ValueError(
            f"--period: {period!r} s; at least {MIN_PERIOD:g} s, where the sampled loop's "
            f"poles still resolve from 1 (below it, the continuous limit is the answer)"
        )
    loaded = load(scenario, overrides)
    params, axis, k_e = analysis_subject(loaded)
    T = loaded.dt if period is None else period
    summary = {
        "scenario": loaded.name,
        **stability_summary(params, axis, k_e, period=T, delay=delay, rigid=rigid),
    }
    if as_json:
        click.echo(json.dumps(summary, indent=2))
    else:
        _print_summary(summary)
    if plot_dir is not None:
        from .report.figures import write_analysis_figures
        from .report.outputs import prepare_out

        K = linearise(params, axis, k_e)
        folder = prepare_out(plot_dir, "--plot")
        write_analysis_figures(
            folder, loaded.name, axis, K, delay=delay, rigid=rigid, units=loaded.units
        )


def _print_summary(summary: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    def limit(v: float | None) -> str:
        return "none up to 1e7" if v is None else f"{v:.6g}"

    console = Console()
    console.print(
        f"[bold]{summary['scenario']}[/bold]: {summary['compensator']}, "
        f"{summary['linearisation']}; servo {summary['servo_model']}"
    )
    console.print(
        f"k_e = {summary['k_e']:g}: continuous "
        f"{'stable' if summary['stable_continuous'] else 'UNSTABLE'}, sampled at "
        f"T = {summary['period']:g} s with {summary['delay']} delay "
        f"{'stable' if summary['stable_sampled'] else 'UNSTABLE'} "
        f"(spectral radius {summary['spectral_radius']:.6f})"
    )
    console.print(
        f"k_e,max continuous: {limit(summary['k_e_max_continuous'])}; "
        f"sampled: {limit(summary['k_e_max_sampled'])}"
    )
    poles = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in summary["poles_continuous"])
    console.print(f"poles: {poles}")
    if summary["conditions"]:
        table = Table("equation", "condition", "margin", "holds")
        for c in summary["conditions"]:
            table.add_row(
                c["equation"],
                c["statement"],
                f"{c['margin']:.4g}",
                "yes" if c["holds"] else "[red]no[/red]",
            )
        console.print(table)


@cli.command("identify")
@click.argument("csv_path", type=click.Path(path_type=Path))
@click.option(
    "--x-r",
    "x_r",
    type=float,
    default=None,
    help="Step size (default: x_r - x at the first sample, from the CSV).",
)
@click.option("--column", default=None, help="Force column (default: F_meas if present, else F).")
@click.option(
    "--k-e",
    "k_e",
    type=float,
    default=None,
    help="Stiffness of the identification surface, if known (separates b and K_m).",
)
@click.option(
    "--range",
    "k_range",
    type=(float, float),
    default=None,
    help="Stiffness range to design the adaptive PI for (default: 0.25 to 4 x G).",
)
@click.option(
    "--k-m",
    "k_m",
    type=float,
    default=None,
    help="Target apparent stiffness for the compliance design (47).",
)
@click.option(
    "--period",
    type=float,
    default=0.001,
    show_default=True,
    help="Control period for the predicted sampled limit.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the estimates and design as JSON.")
@_user_errors
def identify_command(
    csv_path: Path,
    x_r: float | None,
    column: str | None,
    k_e: float | None,
    k_range: tuple[float, float] | None,
    k_m: float | None,
    period: float,
    as_json: bool,
) -> None:
    """Estimate the servo from an open-loop force step (CSV) and suggest gains."""
    from .analysis import AnalysisError, design_from_step, identify_step
    from .sim import Result

    data = Result.read_csv(csv_path).columns
    name = column or ("F_meas" if "F_meas" in data else "F")
    for needed in ("t", name):
        if needed not in data:
            raise AnalysisError(f"{csv_path}: no column {needed!r} (has {', '.join(data)})")
    if x_r is None:
        if "x_r" not in data or "x" not in data:
            raise AnalysisError(
                f"{csv_path}: give --x-r, or columns x_r and x to read the step from"
            )
        x_r = float(data["x_r"][0] - data["x"][0])
    if "x_f" in data and float(abs(data["x_f"]).max()) > 0.0:
        raise AnalysisError(
            f"{csv_path}: x_f is not zero (max |x_f| = {float(abs(data['x_f']).max()):.3g}): "
            "a closed-loop run; identify needs an open-loop step (x_f = 0)"
        )
    fit = identify_step(data["t"], data[name], x_r, k_e=k_e)
    report = design_from_step(fit, k_range, k_m=k_m, period=period)
    if as_json:
        click.echo(json.dumps(report, indent=2))
        return
    click.echo(
        f"a = {fit.a:.5g}, b' = {fit.b_prime:.5g}, forward gain b k_e/b' = "
        f"{fit.forward_gain:.5g} (step {fit.x_r:g}, RMS residual {fit.rms_residual:.3g})"
    )
    design = report["adaptive_pi"]
    if report["servo_model"] == "exact":
        click.echo(f"with k_e = {k_e:g}: b = {fit.b:.5g}, K_m = {fit.K_m:.5g}")
    low, high = design["k_e_range"]
    click.echo(
        f"adaptive PI for k_e in [{low:g}, {high:g}]: k_p0 = {design['k_p0']:.4g}, "
        f"k_i = {design['k_i']:.4g}, alpha = {design['alpha']:.4g} "
        f"({design['margin']:.0%} margin against (29) at k_max)"
    )
    for key in ("predicted_k_e_max_continuous", "predicted_k_e_max_sampled"):
        value = report[key]
        click.echo(
            f"{key.replace('_', ' ')}: {'none up to 1e7' if value is None else f'{value:.5g}'}"
        )
    if k_m is not None:
        click.echo(f"compliance: beta = {report['compliance']['beta']:.5g} for k_m = {k_m:g} (47)")


def main(args: list[str] | None = None) -> None:
    """Console-script entry point: usage errors are one line and exit 2 too."""
    import warnings

    with warnings.catch_warnings():
        # a diverging loop is judged by its verdict, not by numpy's overflow warnings
        warnings.simplefilter("ignore", category=RuntimeWarning)
        try:
            cli.main(args, standalone_mode=False)
        except click.exceptions.Abort:
            click.echo("aborted", err=True)
            sys.exit(1)
        except click.ClickException as exc:
            click.echo(f"error: {exc.format_message()}", err=True)
            sys.exit(exc.exit_code)


if __name__ == "__main__":  # pragma: no cover
    main()
