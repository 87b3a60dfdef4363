"""Running a campaign: chunks of runs on the batch engine, in process or on Dask.

A chunk is a slice of one controller's runs, stepped together by
:func:`compliant.sim.compiled.run_loops`. Each finished chunk is written to
``DIR/chunks/<id>.parquet`` under a temporary name and renamed, so a half-written chunk is
never taken for a finished one, and it carries the identity of what produced it
(:func:`chunk_identity`). Started again with the same ``DIR``, a campaign runs only the
chunks that are missing; a chunk of another identity (another campaign, or this one
changed) is refused, never reused. ``DIR/results.parquet`` is then all chunks in run
order.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .. import __version__
from .._memory import require_memory
from ..control.adaptive_compliance import TargetModel
from ..control.registry import COMPENSATORS
from ..control.stage import ControlStage
from ..models import FaultInjector, ForceSensor, ServoAxis, Surface
from ..report.outputs import write_atomic
from ..scenarios import ARRAY_SECTIONS, Scenario, ScenarioError, run, with_arrays, with_values
from ..sim import SimulationDivergedError
from ..sim.compiled import BYTES_PER_LOOP, Loops, run_loops, stack_params
from ..sim.metrics import metrics
from ..sim.schedule import Schedule
from .spec import Campaign

__all__ = ["chunks_of", "run_campaign", "run_chunk"]


def chunks_of(campaign: Campaign) -> dict[str, pd.DataFrame]:
    """The campaign's runs (:meth:`Campaign.runs`, rows) cut into chunks, by a stable id
    ``<controller>-<chunk>``.

    A chunk holds runs of one controller that share the control period (a ``dt`` axis
    makes several groups), since the compiled engine steps its loops together; an arm
    scenario's chunks hold one run each.
    """
    out: dict[str, pd.DataFrame] = {}
    runs = campaign.runs()
    shared = _shared(campaign, runs)
    for ci, c in enumerate(campaign.controllers):
        mine = runs[runs["controller"] == c.name]
        groups = (
            [g for _, g in mine.groupby(shared, sort=False, dropna=False)] if shared else [mine]
        )
        size = 1 if campaign.base(c.name).arm is not None else campaign.chunk_size
        chunks = [g[k : k + size] for g in groups for k in range(0, len(g), size)]
        for k, chunk in enumerate(chunks):
            out[f"{ci:02d}-{k:05d}"] = chunk.reset_index(drop=True)
    return out


def _shared(campaign: Campaign, runs: pd.DataFrame) -> list[str]:
    """The axes whose value the runs of one chunk must share: the period, the duration,
    and every axis that is not of numbers (strings, booleans), since loops are stepped
    together."""
    return [
        key
        for key in campaign.axes
        if key in ("dt", "duration")
        or runs[key].dtype == bool
        or not pd.api.types.is_numeric_dtype(runs[key])
    ]


def _records(runs: pd.DataFrame) -> list[dict[str, Any]]:
    """The runs as one dict each, of Python numbers (as a scenario's values are)."""
    return runs.to_dict("records")


def _scenario(base: Scenario, campaign: Campaign, run: dict[str, Any]) -> Scenario:
    scenario = with_values(base, {key: run[key] for key in campaign.axes})
    if scenario.robot is not None:
        raise ScenarioError(f"{scenario.name}: a robot scenario is no campaign material")
    if scenario.sweep is not None:
        raise ScenarioError(f"{scenario.name}: campaigns take no [sweep] (make it an axis)")
    return scenario


def compiled(scenario: Scenario) -> bool:
    """Whether the compiled engine runs ``scenario``: one-axis, in contact (no approach:
    its reference is a step), supervised or not, its injected faults (if any) known
    before the run (:attr:`compliant.models.FaultParams.planned`). The others run one by
    one in the scalar loops (the arm one run per chunk, so that Dask spreads them),
    slowly but with the same metrics."""
    faults = scenario.faults
    planned = not faults.active or (faults.planned and scenario.supervisor is not None)
    stepped = not np.any(np.asarray(scenario.reference.approach_speed) > 0)
    return scenario.axis is not None and scenario.proximity is None and planned and stepped


def stacked(scenarios: list[Scenario]) -> Scenario:
    """One scenario for runs that differ only in numbers: each section's parameters hold
    one value per run where the runs differ (:func:`compliant.sim.compiled.stack_params`)."""
    base = scenarios[0]
    if any(s.dt != base.dt or s.duration != base.duration for s in scenarios):
        raise ScenarioError(f"{base.name}: a chunk's runs must share dt and duration")
    if any(s.supervisor != base.supervisor or s.faults != base.faults for s in scenarios):
        raise ScenarioError(f"{base.name}: a chunk's runs must share the supervisor and faults")
    for name in ("changes", "strips", "absent"):
        if any(getattr(s.surface, name) != getattr(base.surface, name) for s in scenarios):
            raise ScenarioError(
                f"{base.name}: environment.{name} differs between the runs of a chunk: "
                f"vary environment.jump_ratio and jump_time instead"
            )
    sections = ("surface", "sensor", "controller", "reference", "axis", "setpoint", "target")
    return dataclasses.replace(
        base,
        **{
            name: stack_params([getattr(s, name) for s in scenarios])
            for name in sections
            if getattr(base, name) is not None
        },
    )


def loops_of(scenario: Scenario, n: int) -> Loops:
    """The ``n`` loops of a one-axis scenario whose parameters hold one value per run
    (:func:`stacked`, :func:`compliant.scenarios.with_arrays`), for
    :func:`compliant.sim.compiled.run_loops`; the schedules stay parameters."""
    if scenario.axis is None:
        raise ScenarioError(f"{scenario.name}: the compiled engine runs the one-axis plant")
    entry = COMPENSATORS[scenario.controller_type]
    compensator = entry.compensator(scenario.controller)
    ref, sp = scenario.reference, scenario.setpoint
    schedule = Schedule(
        ref.x_r,
        ref.s0,
        ref.s_travel,
        ref.s_duration,
        F_r=None if sp is None else sp.F_r,
        rise_time=0.0 if sp is None else sp.rise_time,
    )
    target: Any = "setpoint" if sp is not None else "law"
    if sp is None and "F_m" not in compensator.signal_names:
        t = scenario.target
        if t is None:
            raise ScenarioError(f"{scenario.name}: a compliance run needs a [target] to be judged")
        target = TargetModel(t.tau_m, t.k_m, t.k_d, t.k_s, scenario.dt)
    x0 = scenario.surface.x_e if ref.x0 is None else ref.x0
    faults = None
    if scenario.faults.active:
        faults = FaultInjector(scenario.faults, scenario.dt).plan(scenario.samples)
    return Loops(
        ControlStage(compensator, scenario.supervisor),
        ServoAxis(scenario.axis, Surface(scenario.surface), scenario.dt),
        ForceSensor(scenario.sensor, scenario.dt),
        schedule,
        scenario.samples,
        np.broadcast_to(np.asarray(x0, dtype=float), (n,)).copy(),
        target,
        faults,
    )


def _chunk_scenario(campaign: Campaign, runs: pd.DataFrame, varying: list[str]) -> Scenario:
    """The scenario of a chunk: its first run validated as a scenario, and the numbers
    that vary between its runs (the axes ``varying``) applied as arrays (at array speed
    where they are of ``ARRAY_SECTIONS``; else each run is validated and the runs
    stacked)."""
    head = _records(runs.iloc[:1])[0]
    base = campaign.base(head["controller"])
    first = _scenario(base, campaign, head)
    if all(k.partition(".")[0] in ARRAY_SECTIONS for k in varying):
        return with_arrays(first, {k: runs[k].to_numpy() for k in varying})
    return stacked([first, *(_scenario(base, campaign, r) for r in _records(runs.iloc[1:]))])


def _varying(campaign: Campaign, runs: pd.DataFrame) -> list[str]:
    """The campaign's axes whose value differs between ``runs``."""
    return [k for k in campaign.axes if runs[k].nunique(dropna=False) > 1]


METRICS = ("stable", "reached", "rise_time", "settling_time", "overshoot", "steady_state_error")


def run_chunk(campaign: Campaign, runs: pd.DataFrame) -> pd.DataFrame:
    """Simulate one chunk (rows of :meth:`Campaign.runs` of one controller) and return
    them with their metrics."""
    varying = _varying(campaign, runs)
    if any(k.startswith(("supervisor.", "faults.")) for k in varying):
        return _run_one_by_one(campaign, runs)  # a compiled chunk shares these
    scenario = _chunk_scenario(campaign, runs, varying)
    if not compiled(scenario):
        return _run_one_by_one(campaign, runs)
    loops = loops_of(scenario, len(runs))
    out = run_loops(loops)
    columns = {name: out[name] for name in (*METRICS, "peak_force", "iae")}
    for gain in loops.stage.gains:
        columns[f"final_{gain}"] = out["final"][gain]
    frame = runs.reset_index(drop=True)
    for name, values in columns.items():
        frame[name] = np.asarray(values, dtype=bool if name in ("stable", "reached") else float)
    frame["faults"] = out["faults"]
    return frame


def _run_one_by_one(campaign: Campaign, runs: pd.DataFrame) -> pd.DataFrame:
    """The runs of a chunk the compiled engine does not take, each in its scalar loop."""
    records = _records(runs)
    base = campaign.base(records[0]["controller"])
    rows = []
    for r in records:
        scenario = _scenario(base, campaign, r)
        contact = scenario.proximity is None or scenario.proximity.mode != "avoid"
        try:
            result = run(scenario)
        except SimulationDivergedError:  # non-finite: unstable, nothing to measure
            rows.append({**r, "stable": False, "reached": False, "faults": 0})
            continue
        c = result.columns
        jump = float(result.meta.get("force_jump", 1.0))
        row = {**r, **metrics(c["t"], c["F"], c["F_target"], contact=contact, jump=jump)}
        if scenario.arm is not None:
            row.update(arm_metrics(c, result.meta))
        for gain in result.meta.get("adapted_gains", []):
            row[f"final_{gain}"] = float(c[gain][-1])
        row["faults"] = len(result.meta.get("faults", []))
        rows.append(row)
    return pd.DataFrame(rows)


def arm_metrics(columns: dict[str, np.ndarray], meta: dict[str, Any]) -> dict[str, float]:
    """What an arm run adds to its metrics: the joints' peak torque (a fraction of their
    limits), the effective mass along the normal at first contact (kg,
    :mod:`compliant.arm.redundancy`) and the force's ripple, the peak-to-peak of
    ``F - F_target`` over the last 20 % (force units; the joints' dry friction's, in
    steady contact)."""
    error = columns["F"] - columns["F_target"]
    return {
        "peak_torque_ratio": float(meta["peak_torque_ratio"]),
        "effective_mass": float(meta["effective_mass"]),
        "ripple": float(np.ptp(error[int(0.8 * len(error)) :])),
    }


IDENTITY_KEY = b"compliant.chunk"


def _check_values(campaign: Campaign, bases: dict[str, Scenario]) -> None:
    """Every value of every axis, with each controller's base scenario, validated before
    any chunk runs (a value bad only in a later chunk was refused after the first ran).
    An axis of more than ``CHECKED`` distinct numbers is checked at its least and its
    largest (a random design's million draws: the bounds are what a field refuses)."""
    for key in campaign.axes:
        values = pd.unique(campaign.points[key])
        if len(values) > CHECKED and pd.api.types.is_numeric_dtype(values):
            values = np.array([np.min(values), np.max(values)])
        for value in values:
            for base in bases.values():
                with_values(base, {key: value.item() if hasattr(value, "item") else value})


#: The distinct values of an axis checked one by one before a campaign runs.
CHECKED = 1000


def chunk_identity(base: Scenario, runs: pd.DataFrame) -> str:
    """What produced a chunk: the package version, ``XLA_FLAGS`` (the compiled engine's
    arithmetic: without fused multiply-add its last digits differ), its controller's
    ``base`` scenario as data (built-in or file, with the campaign's overrides) and its
    runs' points. A chunk on disk whose identity differs is another campaign's, or this
    one's before a change."""
    content = {
        "version": __version__,
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "scenario": base.data,
    }
    digest = hashlib.sha256(json.dumps(content, sort_keys=True, default=repr).encode())
    for name in runs.columns:  # in order: its name and kind, then its values
        values = runs[name].to_numpy()
        digest.update(json.dumps([name, values.dtype.kind, len(values)]).encode())
        if values.dtype.kind in "biuf":  # numbers by their bytes (little-endian)
            digest.update(values.astype(values.dtype.newbyteorder("<")).tobytes())
        else:
            digest.update(json.dumps(values.tolist(), default=repr).encode())
    return digest.hexdigest()


def _write_parquet(frame: pd.DataFrame, path: Path, identity: str | None = None) -> None:
    table = pa.Table.from_pandas(frame, preserve_index=False)
    if identity is not None:
        table = table.replace_schema_metadata(
            {**(table.schema.metadata or {}), IDENTITY_KEY: identity.encode()}
        )
    write_atomic(path, lambda tmp: pq.write_table(table, tmp), suffix=".tmp")


def _finished(path: Path, identity: str) -> bool:
    """Whether ``path`` is this chunk, finished; a chunk of other content is refused."""
    if not path.exists():
        return False
    if not path.is_file():
        raise ScenarioError(f"{path}: a chunk's place holds something that is not a file")
    try:
        stored = (pq.read_schema(path).metadata or {}).get(IDENTITY_KEY)
    except (OSError, pa.ArrowInvalid):
        raise ScenarioError(f"{path}: not a readable chunk; remove it to run it again") from None
    if stored != identity.encode():
        raise ScenarioError(
            f"{path.parent.parent}: holds results of another campaign, or of this one before "
            f"a change or from another version of compliant (chunk {path.stem} differs): "
            "use a new --out, or remove the folder"
        )
    return True


CONNECT_SECONDS = 10.0


def _connect(address: str) -> Any:
    """A Dask client of the scheduler at ``address``, or ``ValueError`` in one line within
    ``CONNECT_SECONDS`` (Dask itself may wait forever on a server that is not one)."""
    from dask.distributed import Client

    result: dict[str, Any] = {}

    def connect() -> None:
        try:
            result["client"] = Client(address, timeout=f"{CONNECT_SECONDS}s")
        except BaseException as exc:  # reported below, in the caller's thread
            result["error"] = exc

    thread = threading.Thread(target=connect, daemon=True)
    thread.start()
    thread.join(CONNECT_SECONDS + 2.0)
    if "client" in result:
        return result["client"]
    why = result.get("error", f"no answer within {CONNECT_SECONDS:g} s")
    raise ValueError(f"--scheduler {address!r}: no Dask scheduler there ({why})")


def run_campaign(
    campaign: Campaign,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    on_chunk: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    """Run the chunks ``out/chunks`` lacks (in process, or on Dask), then write
    ``out/results.parquet``. ``workers`` starts a local Dask cluster of that many
    processes; ``scheduler`` uses an existing one. ``on_chunk(id)`` follows progress."""
    if scheduler is not None and not scheduler.strip():
        raise ValueError("--scheduler: give an address (host:port), or leave it out")
    chunks = chunks_of(campaign)
    bases = {c.name: campaign.base(c.name) for c in campaign.controllers}
    largest = max(len(runs) for runs in chunks.values())
    require_memory(
        largest * BYTES_PER_LOOP * max(1, workers or 1),
        f"{campaign.name}: chunks of up to {largest:,} runs (chunk_size)",
    )
    _check_values(campaign, bases)
    identities = {
        cid: chunk_identity(bases[runs["controller"].iloc[0]], runs) for cid, runs in chunks.items()
    }
    client = _connect(scheduler) if scheduler else None  # before anything is written
    out = Path(out)
    folder = out / "chunks"
    folder.mkdir(parents=True, exist_ok=True)
    for leftover in folder.glob(".*.tmp"):  # a chunk being written when a run was killed
        leftover.unlink()
    todo = {
        cid: runs
        for cid, runs in chunks.items()
        if not _finished(folder / f"{cid}.parquet", identities[cid])
    }

    def done(cid: str, frame: pd.DataFrame) -> None:
        _write_parquet(frame, folder / f"{cid}.parquet", identities[cid])
        if on_chunk is not None:
            on_chunk(cid)

    if todo and (workers or client):
        from dask.distributed import Client, LocalCluster, as_completed

        from .cores import ONE_THREAD, OneCore, cores

        cluster = None
        if client is None:
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",
                env=ONE_THREAD,
            )
            client = Client(cluster)
            client.register_plugin(OneCore(cores()))  # one core each (campaign.cores)
        with client:
            # sent once, not with each chunk; not hashed (Dask's hash of 1e6 points: 14 s)
            spec = client.scatter(campaign, broadcast=True, hash=False)
            futures = {
                client.submit(run_chunk, spec, runs, pure=False): cid for cid, runs in todo.items()
            }
            for future in as_completed(futures):
                done(futures[future], future.result())
        if cluster is not None:
            cluster.close()
    else:
        if client is not None:
            client.close()
        for cid, runs in todo.items():
            done(cid, run_chunk(campaign, runs))
    frames = [pd.read_parquet(folder / f"{cid}.parquet") for cid in sorted(chunks)]
    results = pd.concat(frames, ignore_index=True).sort_values("run", ignore_index=True)
    _write_parquet(results, out / "results.parquet")
    return results
