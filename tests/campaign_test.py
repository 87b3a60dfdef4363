"""Campaigns: metrics, chunked runs that resume, Dask, and the paper-uniformity study."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from compliant.analysis import k_e_max_continuous, linearise
from compliant.campaign import chunks_of, load_campaign, metrics, run_campaign
from compliant.control import PIDParams
from compliant.scenarios import ScenarioError, load, run, with_values

SMALL = """
name = "small"
duration = 2.0
chunk_size = 3
[axes."environment.k_en"]
log = [10.0, 1000.0, 4]
[[controllers]]
name = "adaptive PI"
scenario = "paper-6.1"
set = ["environment.changes=[]"]
[[controllers]]
name = "MRAC"
scenario = "paper-6.2"
set = ["environment.changes=[]"]
"""


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return load_campaign(str(path))


def test_metrics_of_a_first_order_response():
    tau, t = 0.2, np.arange(0, 5.0, 1e-4)
    F = 10.0 * (1 - np.exp(-t / tau))
    m = metrics(t, F, np.full_like(t, 10.0))
    assert m["stable"] and m["overshoot"] == 0.0
    assert m["rise_time"] == pytest.approx(tau * math.log(9), abs=2e-4)
    assert m["settling_time"] == pytest.approx(tau * math.log(50), abs=2e-4)
    assert m["iae"] == pytest.approx(10 * tau, rel=1e-3)
    growing = 10 + np.exp(0.5 * t) * np.sin(20 * t)
    assert not metrics(t, growing, np.full_like(t, 10.0))["stable"]


def test_a_run_settled_short_of_its_setpoint_is_stable_but_not_reached():
    """The campaign's ``reached``: the force within 5% of the final target over the last
    10% of the run. A first-order response to 9.4 of 10 lb is stable and settled, not
    reached; to 9.6, reached; one still below at the end, neither settled nor reached;
    the compiled engine's streaming metrics say the same of each."""
    from compliant.sim.metrics import Streaming

    t = np.arange(0, 5.0, 1e-3)
    target = np.full_like(t, 10.0)
    runs = {9.4: False, 9.6: True}
    for final, reached in runs.items():
        m = metrics(t, final * (1 - np.exp(-t / 0.2)), target)
        assert m["stable"] and m["reached"] is reached
    slow = 10.0 * (1 - np.exp(-t / 3.0))
    assert metrics(t, slow, target)["reached"] is False
    F = np.stack([f * (1 - np.exp(-t / 0.2)) for f in runs] + [slow], axis=1)
    stream = Streaming(len(t), 1e-3, np.full(3, 10.0))
    out = stream.finish(stream.fold(stream.start(), 0, F, target))
    assert out["reached"].tolist() == [False, True, False]


def test_chunks_and_runs(small):
    assert len(small.runs()) == 8
    chunks = chunks_of(small)
    assert [len(c) for c in chunks.values()] == [3, 1, 3, 1]  # chunks never mix controllers


def test_an_interrupted_campaign_resumes_to_the_same_results(small, tmp_path):
    whole = run_campaign(small, tmp_path / "whole")

    class KilledError(Exception):
        pass

    seen = []

    def kill_after_two(cid):
        seen.append(cid)
        if len(seen) == 2:
            raise KilledError

    with pytest.raises(KilledError):
        run_campaign(small, tmp_path / "resumed", on_chunk=kill_after_two)
    chunks = tmp_path / "resumed" / "chunks"
    assert len(list(chunks.glob("*.parquet"))) == 2
    (chunks / ".00-00001.parquet.tmp").write_bytes(b"half a chunk")  # a crash mid-write
    resumed = run_campaign(small, tmp_path / "resumed")
    pd.testing.assert_frame_equal(resumed, whole)
    assert pd.read_parquet(tmp_path / "resumed" / "results.parquet").equals(whole)
    assert not list(chunks.glob(".*.tmp"))  # the half-written chunk is gone


def test_resuming_skips_finished_chunks(small, tmp_path, monkeypatch):
    """A spy on the chunk runner: the second run of a finished campaign runs no chunk."""
    from compliant.campaign import runner

    run_campaign(small, tmp_path)
    calls = []
    real = runner.run_chunk
    monkeypatch.setattr(runner, "run_chunk", lambda c, runs: calls.append(runs) or real(c, runs))
    (tmp_path / "chunks" / "01-00000.parquet").unlink()
    run_campaign(small, tmp_path)
    assert [r["run"].iloc[0] for r in calls] == [4]  # only the removed chunk (MRAC, runs 4-6)


@pytest.mark.parametrize(
    "change",
    [
        lambda text: text.replace("log = [10.0, 1000.0, 4]", "log = [20.0, 1000.0, 4]"),
        lambda text: text.replace(
            'set = ["environment.changes=[]"]\n[[controllers]]',
            'set = ["environment.changes=[]", "controller.k_i=0.3"]\n[[controllers]]',
        ),
        lambda text: text.replace('name = "adaptive PI"', 'name = "another"'),
    ],
    ids=["axis range", "gain", "another campaign"],
)
def test_a_changed_campaign_never_reuses_old_chunks(tmp_path, change):
    first, second = tmp_path / "first.toml", tmp_path / "second.toml"
    first.write_text(SMALL)
    second.write_text(change(SMALL))
    assert second.read_text() != SMALL
    run_campaign(load_campaign(str(first)), tmp_path / "out")
    with pytest.raises(ScenarioError, match="holds results of another campaign"):
        run_campaign(load_campaign(str(second)), tmp_path / "out")
    fresh = run_campaign(load_campaign(str(second)), tmp_path / "fresh")
    assert len(fresh) == 8


def test_a_directory_in_a_chunks_place_is_refused(small, tmp_path):
    (tmp_path / "chunks" / "00-00000.parquet").mkdir(parents=True)
    with pytest.raises(ScenarioError, match="not a file"):
        run_campaign(small, tmp_path)


DASK_NOISE = pytest.mark.filterwarnings(
    "ignore::ResourceWarning", "ignore::pytest.PytestUnraisableExceptionWarning"
)


@DASK_NOISE
def test_a_local_dask_cluster_gives_the_same_results(small, tmp_path):
    pd.testing.assert_frame_equal(
        run_campaign(small, tmp_path / "dask", workers=2), run_campaign(small, tmp_path / "local")
    )


PINNED = """
import json, os, sys, threading
from types import SimpleNamespace
from compliant.campaign.cores import OneCore, cores

allowed = cores()
threading.Thread(target=threading.Event().wait, args=(30,), daemon=True).start()  # one it had
OneCore(allowed).setup(SimpleNamespace(name=int(sys.argv[1])))
later = []
thread = threading.Thread(target=lambda: later.append(sorted(os.sched_getaffinity(0))))
thread.start()
thread.join()
threads = {tuple(sorted(os.sched_getaffinity(int(t)))) for t in os.listdir("/proc/self/task")}
print(json.dumps([allowed, sorted(threads), later]))
"""


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="no CPU affinity here")
@pytest.mark.parametrize("name", [0, 1, 3])
def test_a_local_worker_is_kept_on_one_core_with_every_thread(name):
    """Worker ``i`` of a local cluster: all its threads, those it had and those it starts,
    on the ``i``-th core it may use (modulo their number)."""
    command = [sys.executable, "-c", PINNED, str(name)]
    out = subprocess.run(command, capture_output=True, text=True, check=True).stdout
    allowed, threads, later = json.loads(out)
    core = allowed[name % len(allowed)]
    assert threads == [[core]]
    assert later == [[core]]


def test_bad_campaigns_name_what_is_wrong(tmp_path):
    with pytest.raises(ScenarioError, match="unknown campaign"):
        load_campaign("no-such")
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace("log = [10.0, 1000.0, 4]", "log = [0.0, 1000.0, 4]"))
    with pytest.raises(ScenarioError, match="bounds must be > 0"):
        load_campaign(str(bad))
    bad.write_text(
        SMALL.replace('set = ["environment.changes=[]"]', 'set = ["controller.k_q=1"]', 1)
    )
    with pytest.raises(ScenarioError, match=r"controller\.k_q: unknown key"):
        load_campaign(str(bad))


@pytest.mark.slow
@DASK_NOISE
def test_paper_uniformity_fixed_pi_limit_matches_the_analysis(tmp_path, same_image):
    from click.testing import CliRunner

    from compliant.cli import cli

    # one worker: as fast as two here (31 s), and the suite's other process has the other
    # core (a Dask cluster's results are test_a_local_dask_cluster_gives_the_same_results')
    result = CliRunner().invoke(
        cli, ["campaign", "paper-uniformity", "--out", str(tmp_path), "--workers", "1"]
    )
    assert result.exit_code == 0, result.output
    results = pd.read_parquet(tmp_path / "results.parquet")
    assert len(results) == 1000
    assert (results.groupby("controller").size() == 200).all()
    pi = results[results["controller"] == "fixed PI"].sort_values("environment.k_en")
    first = pi[~pi["stable"]]["environment.k_en"].min()
    last = pi[pi["stable"] & (pi["environment.k_en"] < first)]["environment.k_en"].max()
    axis = load("paper-6.1").axis
    predicted = k_e_max_continuous(axis, linearise(PIDParams(1e-3, 0.004, 0.1), axis, 100.0))
    assert math.sqrt(first * last) == pytest.approx(predicted, rel=0.05)
    assert pi[pi["environment.k_en"] < 0.9 * predicted]["stable"].all()
    assert not pi[pi["environment.k_en"] > 1.1 * predicted]["stable"].any()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["controllers"]["fixed PI"]["first_unstable_environment.k_en"] == first
    docs = Path(__file__).resolve().parents[1] / "docs" / "img"
    for name in ("metrics.png", "stability.png"):  # docs/uniformity.md shows these
        same_image(tmp_path / name, docs / f"uniformity-{name}")


def test_a_period_axis_makes_chunks_of_one_period_each(tmp_path):
    path = tmp_path / "periods.toml"
    path.write_text(
        SMALL.replace("chunk_size = 3", "chunk_size = 10") + "[axes.dt]\nvalues = [0.001, 0.002]\n"
    )
    campaign = load_campaign(str(path))
    assert all(chunk["dt"].nunique() == 1 for chunk in chunks_of(campaign).values())
    results = run_campaign(campaign, tmp_path / "out")
    assert len(results) == 16 and set(results["dt"]) == {0.001, 0.002}


def test_string_and_boolean_axes_run_and_match_single_runs(tmp_path):
    """Axis values travel as data: a string (MRAC's alpha form) and a boolean (the surface's
    keep_force) vary like numbers; each chunk holds one value of each, and every run equals
    the same scenario run alone."""
    path = tmp_path / "forms.toml"
    path.write_text(
        """
name = "forms"
duration = 3.0
[axes."controller.alpha_form"]
values = ["by-parts", "integral"]
[axes."environment.keep_force"]
values = [true, false]
[[controllers]]
name = "MRAC"
scenario = "paper-6.2"
set = ["environment.changes=[[1.5, 50.0]]", "controller.gamma1=1e-5"]
"""
    )
    campaign = load_campaign(str(path))
    assert [len(c) for c in chunks_of(campaign).values()] == [1, 1, 1, 1]
    results = run_campaign(campaign, tmp_path / "out").set_index(
        ["controller.alpha_form", "environment.keep_force"]
    )
    for form in ("by-parts", "integral"):
        for keep in (True, False):
            alone = load(
                "paper-6.2",
                [
                    "duration=3.0",
                    "environment.changes=[[1.5, 50.0]]",
                    "controller.gamma1=1e-5",
                    f"controller.alpha_form={form!r}".replace("'", '"'),
                    f"environment.keep_force={str(keep).lower()}",
                ],
            )
            r = run(alone)
            row = results.loc[(form, keep)]
            assert row["peak_force"] == pytest.approx(float(np.max(r["F"])), abs=1e-9)
            assert row["final_alpha"] == pytest.approx(float(r["alpha"][-1]), abs=1e-12)
    assert results.loc[("by-parts", True), "iae"] != results.loc[("by-parts", False), "iae"]
    assert (
        results.loc[("integral", True), "final_alpha"]
        != results.loc[("by-parts", True), "final_alpha"]
    )


def test_two_controllers_with_one_name_are_refused(tmp_path):
    path = tmp_path / "twice.toml"
    path.write_text(SMALL.replace('name = "MRAC"', 'name = "adaptive PI"'))
    with pytest.raises(ScenarioError, match="'adaptive PI' is used twice"):
        load_campaign(str(path))


def test_the_velocity_form_runs_in_a_campaign(tmp_path):
    velocity = (
        "controller={type='adaptive-pid-velocity', w_p=0.5, w_v=1.0, alpha1=50.0, alpha2=0.1,"
        " beta1=0.05, beta2=1e-3, lambda1=100.0, lambda2=1.0, sigma1=0.01, sigma2=0.01,"
        " sigma3=0.01, k_p0=0.005, k_v0=0.5}"
    )
    path = tmp_path / "velocity.toml"
    path.write_text(
        f"""
name = "velocity"
duration = 3.0
[axes."environment.k_en"]
values = [30.0, 300.0]
[[controllers]]
name = "velocity form"
scenario = "paper-6.1"
set = ["environment.changes=[]", "{velocity}"]
"""
    )
    results = run_campaign(load_campaign(str(path)), tmp_path / "out")
    for k_en, row in zip((30.0, 300.0), results.itertuples(), strict=True):
        alone = run(
            load(
                "paper-6.1",
                ["duration=3.0", "environment.changes=[]", velocity, f"environment.k_en={k_en}"],
            )
        )
        # the compiled engine equals the scalar loop to 1e-9
        assert row.final_k_v == pytest.approx(float(alone["k_v"][-1]), abs=1e-9)
        assert row.iae == pytest.approx(
            float(
                np.sum(
                    np.abs(alone["F"] - alone["F_target"])[1:]
                    + np.abs(alone["F"] - alone["F_target"])[:-1]
                )
                * 5e-4
            ),
            rel=1e-9,
        )


def test_supervised_arm_and_proximity_scenarios_are_campaign_material(tmp_path):
    path = tmp_path / "mixed.toml"
    path.write_text(
        """
name = "mixed"
duration = 1.0
[axes."environment.k_en"]
values = [50.0, 100.0]
[[controllers]]
name = "supervised"
scenario = "fault-nonfinite"
set = ["faults.nonfinite=[0.5]"]
[[controllers]]
name = "arm"
scenario = "paper-6.1-arm"
[[controllers]]
name = "follow"
scenario = "proximity-follow"
"""
    )
    spec = load_campaign(str(path))
    chunks = chunks_of(spec)
    arm = [runs for runs in chunks.values() if runs["controller"].iloc[0] == "arm"]
    assert [len(runs) for runs in arm] == [1, 1]  # one arm run a task
    results = run_campaign(spec, tmp_path / "out")
    assert len(results) == 6
    for row in results.itertuples():
        base = spec.base(row.controller)
        alone = run(with_values(base, {"environment.k_en": row._3}))
        c = alone.columns
        contact = row.controller != "follow" or base.proximity.mode != "avoid"
        expected = metrics(c["t"], c["F"], c["F_target"], contact=contact)
        assert row.stable == expected["stable"]
        assert row.iae == pytest.approx(expected["iae"], rel=1e-12)
        assert row.faults == len(alone.meta["faults"])
    assert (results[results.controller == "supervised"]["faults"] > 0).all()  # the NaN at 0.5 s


def test_a_supervised_campaign_is_compiled_and_each_run_is_its_own(tmp_path, monkeypatch):
    """fault-stiffness-jump over the stiffness (its force stop of 11 lb trips on the
    stiffer surfaces only) runs in the compiled engine, its supervisor included: every
    run's metrics and fault count those of the run alone. Varying a supervisor's limit
    (which a compiled chunk shares) runs one by one, each run under its own limit."""
    from compliant.campaign import runner

    one_by_one = []
    original = runner._run_one_by_one
    monkeypatch.setattr(
        runner, "_run_one_by_one", lambda c, r: one_by_one.append(len(r)) or original(c, r)
    )
    text = """
name = "supervised"
duration = 2.4
[axes."environment.k_en"]
values = [20.0, 100.0, 200.0]
{limit}
[[controllers]]
name = "jump"
scenario = "fault-stiffness-jump"
{set}
"""
    fixed = tmp_path / "fixed.toml"
    fixed.write_text(text.format(limit="", set='set = ["supervisor.F_stop=11.0"]'))
    varied = tmp_path / "varied.toml"
    limit = '[axes."supervisor.F_stop"]\nvalues = [20.0, 11.0]'
    varied.write_text(text.format(limit=limit, set=""))
    frames = []
    for path in (fixed, varied):
        spec = load_campaign(str(path))
        frames.append((spec, run_campaign(spec, tmp_path / path.stem)))
        assert bool(one_by_one) == (path == varied)  # compiled; one by one
    for spec, frame in frames:
        for row in frame.to_dict("records"):
            values = {k: row[k] for k in ("environment.k_en", "supervisor.F_stop") if k in row}
            alone = run(with_values(spec.base("jump"), values))
            c = alone.columns
            expected = metrics(c["t"], c["F"], c["F_target"])
            assert row["stable"] == expected["stable"]
            assert row["iae"] == pytest.approx(expected["iae"], rel=1e-9)
            assert row["faults"] == len(alone.meta["faults"])
        assert 0 < frame["faults"].sum() < len(frame)


@pytest.mark.parametrize("spacing", ["log", "linear"])
@pytest.mark.parametrize("plot", ["plot_metrics", "plot_stability_map"])
def test_a_large_campaign_is_drawn_thinned_and_looks_the_same(tmp_path, plot, spacing, monkeypatch):
    """20,000 runs a curve, spaced evenly on the (log) axis or not, drawn thinned (5 times
    ``DRAWN``) and drawn whole: the same figure but for a few pixels, with a curve's
    extremes, its gaps (unstable runs) and an unstable run's marker all kept."""
    import matplotlib.image

    from compliant.campaign import figures

    n = 20_000
    k = np.geomspace(1.0, 1e5, n) if spacing == "log" else np.linspace(1.0, 1e5, n)
    stable = ~((k > 3000) & (k < 6000)) & (k < 6e4)
    stable[n // 3] = False  # one unstable run alone: its bucket's marker must be red
    results = pd.DataFrame(
        {
            "controller": "adaptive PI",
            "environment.k_en": k,
            "stable": stable,
            "settling_time": 0.2 + 0.1 * np.log(k) + (k > 4500) + 3.0 * (np.arange(n) == n // 2),
            "overshoot": np.sqrt(k) / 100 * (np.arange(n) % 2),  # a band: every bucket's extremes
            "steady_state_error": 1 / k,
            "iae": np.log(k),
        }
    )
    draw = getattr(figures, plot)
    draw(results, "environment.k_en", tmp_path / "thin.png", title="t")
    monkeypatch.setattr(figures, "DRAWN", 10**9)
    draw(results, "environment.k_en", tmp_path / "whole.png", title="t")
    a, b = (matplotlib.image.imread(tmp_path / f"{name}.png") for name in ("thin", "whole"))
    assert a.shape == b.shape
    assert (np.abs(a - b).max(axis=-1) > 0.25).sum() < 400  # 320: the band's last column
    x, marked = figures._marked(results, "environment.k_en")
    settled = np.where(stable, figures.SETTLED, figures.UNSTABLE)  # every run settles
    assert np.array_equal(x, k) and np.array_equal(marked, settled)  # not thinned: all drawn
    monkeypatch.undo()
    x, marked = figures._marked(results, "environment.k_en")
    buckets = figures._buckets(k, figures.DRAWN)
    alone = next(i for i, b in enumerate(buckets) if n // 3 in b)
    assert len(x) == len(buckets) <= figures.DRAWN  # drawn whole, hidden
    assert marked[alone] == figures.UNSTABLE


def test_a_local_cluster_starts_its_workers_with_one_thread_libraries(small, tmp_path, monkeypatch):
    """The workers kept on one core start with BLAS and OpenMP on one thread: idle
    threads that spin on the worker's only core take it from the loop."""
    import dask.distributed

    asked = {}

    class RefusedError(Exception):
        pass

    def cluster(**options):
        asked.update(options)
        raise RefusedError

    monkeypatch.setattr(dask.distributed, "LocalCluster", cluster)
    with pytest.raises(RefusedError):
        run_campaign(small, tmp_path, workers=2)
    assert asked["n_workers"] == 2 and asked["threads_per_worker"] == 1
    threads = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
    assert {asked["env"][name] for name in threads} == {"1"}


def test_a_run_whose_period_is_not_a_number_is_refused_not_dropped(tmp_path):
    """A period axis holding NaN: the run keeps its chunk (grouping drops no run) and is
    refused by the scenario's rules, in one line naming dt."""
    from compliant.campaign import run_chunk

    path = tmp_path / "nan.toml"
    path.write_text(
        SMALL.replace("chunk_size = 3", "chunk_size = 10") + "[axes.dt]\nvalues = [0.001, nan]\n"
    )
    campaign = load_campaign(str(path))
    chunks = chunks_of(campaign)
    assert sum(len(c) for c in chunks.values()) == len(campaign.runs()) == 16
    odd = [c for c in chunks.values() if c["dt"].isna().all()]
    assert len(odd) == 2  # one a controller
    with pytest.raises(ScenarioError, match="dt"):
        run_chunk(campaign, odd[0])


def test_a_value_that_is_not_a_number_is_refused_not_replaced(tmp_path):
    """A chunk whose stiffness axis holds 100 and NaN: the NaN run is refused by the
    scenario's rules, never run with its neighbour's value."""
    from compliant.campaign import run_chunk

    path = tmp_path / "nan.toml"
    path.write_text(SMALL.replace("log = [10.0, 1000.0, 4]", "values = [100.0, nan]"))
    campaign = load_campaign(str(path))
    with pytest.raises(ScenarioError, match="k_en"):
        run_chunk(campaign, next(iter(chunks_of(campaign).values())))


def test_chunk_identity_tells_apart_axes_swapped_with_their_values(small):
    """Two campaigns whose two axes trade names and values are two campaigns."""
    from compliant.campaign.runner import chunk_identity

    base = small.base("adaptive PI")
    one = pd.DataFrame({"run": [0, 1], "a": [1.0, 2.0], "b": [3.0, 4.0]})
    two = pd.DataFrame({"run": [0, 1], "b": [1.0, 2.0], "a": [3.0, 4.0]})
    assert chunk_identity(base, one) != chunk_identity(base, two)
    assert chunk_identity(base, one) == chunk_identity(base, one.copy())
    assert chunk_identity(base, one) != chunk_identity(base, one.assign(a=[1.0, 2.5]))


def test_chunks_of_another_version_are_refused_and_said_so(small, tmp_path, monkeypatch):
    from compliant.campaign import runner

    run_campaign(small, tmp_path)
    monkeypatch.setattr(runner, "__version__", "0.0.0+another")
    with pytest.raises(ScenarioError, match="another version of compliant"):
        run_campaign(small, tmp_path)


def test_a_stability_map_tells_a_settled_run_from_one_still_under_way():
    """Three marks: unstable, stable but not settled by the run's end (settling time inf:
    a slow transient, as MRAC's on the arm with a slow adaptation), settled; a thinned
    bucket takes its worst run's."""
    from compliant.campaign import figures

    runs = pd.DataFrame(
        {
            "k": [1.0, 2.0, 3.0, 4.0],
            "stable": [True, True, False, True],
            "settling_time": [0.5, math.inf, math.inf, 4.9],
        }
    )
    x, mark = figures._marked(runs, "k")
    assert x.tolist() == [1.0, 2.0, 3.0, 4.0]
    S, U, X = figures.SETTLED, figures.UNSETTLED, figures.UNSTABLE
    assert mark.tolist() == [S, U, X, S] and len({S, U, X}) == 3
    k = np.arange(1, 10 * figures.DRAWN + 1, dtype=float)
    last = figures._buckets(k, figures.DRAWN)[-1]  # many runs: its marker is its middle run's
    settling = np.ones(len(k))
    settling[last[0]] = math.inf  # one run of the bucket, not the middle one
    many = pd.DataFrame({"k": k, "stable": True, "settling_time": settling})
    _, thinned = figures._marked(many, "k")
    assert len(last) > 2 and thinned[-1] == U and set(thinned[:-1].tolist()) == {S}
    no_times = runs.drop(columns="settling_time")  # results of a user's own: two marks
    assert figures._marked(no_times, "k")[1].tolist() == [S, S, X, S]
