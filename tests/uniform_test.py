"""The uniform force law (U1)-(U2): its stability condition against the roots of the loop's
characteristic polynomial, its converged response against the closed loop computed by
scipy, and the claims of ``uniformity-5-decades`` on a sample of its grid."""

import math

import numpy as np
import pytest
import scipy.signal

from compliant.analysis import sampled_poles
from compliant.campaign import load_campaign
from compliant.campaign.runner import run_chunk
from compliant.control import ControlStage, Uniform, UniformParams
from compliant.control.linear import Linearisation, pid_fraction
from compliant.control.stage import _SIGNATURES
from compliant.control.uniform import ratio_bound
from compliant.models import ForceSensor, ForceSensorParams, ServoAxis, Surface, SurfaceParams
from compliant.scenarios import load, run
from compliant.sim.loop import simulate

DT = 1e-3
SERVO = load("uniform").axis  # the paper's: a = 10, b = 25, K_m = 1e4 lb/in
A, B, K_M = SERVO.a, SERVO.b, SERVO.K_m
STIFFNESS = np.geomspace(1.0, 1e5, 11)  # lb/in
RATIOS = (0.01, 0.1, 1.0, 10.0, 100.0)  # true over assumed stiffness


def law(**values):
    return UniformParams(dt=DT, K_m=K_M, b=B, k_min=1.0, k_max=1e5, **values)


def loop_stable(p, k_e, r):
    """Roots of the continuous loop: servo (1) on a spring ``k_e`` (``x_c -> F`` is
    ``k_e b / (s^2 + a s + b')``) closed by (U1) at ``k_s = k_e / r``, built here from the
    formula, not from the law's code."""
    k_s = k_e / r
    g = K_M * k_s / (K_M + k_s)
    b_prime = (K_M + k_e) / SERVO.J_m
    plant_num, plant_den = [k_e * B], [1.0, A, b_prime]
    law_num, law_den = [p.kappa / k_s, 1.0 / (p.tau * g)], [1.0, 0.0]
    char = np.polyadd(np.polymul(plant_den, law_den), np.polymul(plant_num, law_num))
    return bool(np.all(np.roots(char).real < 0))


@pytest.mark.parametrize("kappa", [0.8, 0.1])
def test_condition_u3_is_what_the_roots_say(kappa):
    """The docstring's Routh condition ``r K_m (a kappa tau - 1) + k_e (a tau - 1) +
    a tau K_m > 0``, against the roots; (U3) holds for the defaults and for no kappa with
    a kappa tau < 1, which a large enough underestimate makes unstable."""
    p = law(kappa=kappa)
    predicted, found = [], []
    for k_e in STIFFNESS:
        for r in (*RATIOS, 1e4):
            a_tau = A * p.tau
            predicted.append(r * K_M * (a_tau * kappa - 1) + k_e * (a_tau - 1) + a_tau * K_M > 0)
            found.append(loop_stable(p, k_e, r))
    assert predicted == found
    u3 = p.conditions(SERVO, 100.0)[-1]
    assert u3.equation == "(U3)" and u3.holds == (kappa == 0.8)
    assert all(found) == (kappa == 0.8)


def test_the_sampled_loop_with_delay_is_stable_at_every_stiffness():
    """compliant.analysis's sampled loop (1 ms, one sample late) on the law's linearisation:
    inside the unit circle from 1 to 1e5 lb/in, and beyond it for a doubled rate."""
    p = law()
    for k_e in STIFFNESS:
        z = sampled_poles(SERVO, p.linearise(SERVO, k_e), k_e, DT, delay=1)
        assert np.max(np.abs(z)) < 1.0
    # (25) on the converged gains holds everywhere, by a margin the stiffness does not erode
    assert all(c.holds for k in STIFFNESS for c in p.conditions(SERVO, k))


@pytest.mark.parametrize("k_e", [30.0, 1e4])
def test_converged_it_answers_a_setpoint_step_as_the_closed_loop_does(k_e):
    """Noise-free, after 6 s on the surface (the estimate converged), a 1 lb setpoint step:
    the simulated force against the step response of the continuous closed loop with the
    law (U1) at the ``k_s`` it had settled on, computed by scipy."""
    p = law()
    n = 9001
    t = np.arange(n) * DT
    F_r = np.where(t < 1.0, 5.0 * (1.0 - np.cos(np.pi * t)), 10.0)
    F_r[t >= 6.0] = 11.0
    surface = Surface(SurfaceParams(x_e=0.0, k_en=k_e, c_e=0.0))
    axis = ServoAxis(SERVO, surface, DT)
    stage = ControlStage(Uniform(p))
    result = simulate(stage, axis, ForceSensor(ForceSensorParams(), DT), x_r=np.zeros(n), F_r=F_r)
    step = int(6.0 / DT)
    k_s = result["k_s"][step - 1]
    assert k_s == pytest.approx(k_e, rel=0.02)  # converged (k_s: 2 standard errors above)
    assert np.ptp(result["k_s"][step:]) < 0.02 * k_e  # and about that through the step
    g = K_M * k_s / (K_M + k_s)
    b_prime = (K_M + k_e) / SERVO.J_m
    L_num = np.polymul([k_e * B], [p.kappa / k_s, 1.0 / (p.tau * g)])
    L_den = np.polymul([1.0, A, b_prime], [1.0, 0.0])
    closed = scipy.signal.lti(L_num, np.polyadd(L_den, L_num))
    _, expected = scipy.signal.step(closed, T=t[step:] - t[step])
    got = result["F"][step:] - result["F"][step]
    assert np.max(np.abs(got - expected)) < 0.01  # lb, of a 1 lb step (the period's share)
    assert abs(got[-1] - 1.0) < 0.005


def test_its_inputs_and_bad_values():
    assert _SIGNATURES[Uniform.inputs] == 4
    stage = ControlStage(Uniform(law()))
    with pytest.raises(ValueError, match="needs the measured position x"):
        stage.step(1.0, F_r=10.0)
    with pytest.raises(ValueError, match="position x"):
        Uniform(law()).step(10.0, 1.0, math.nan, 0.0)
    with pytest.raises(ValueError, match="k_min"):
        UniformParams(dt=DT, K_m=K_M, b=B, k_min=10.0, k_max=1.0)
    for delay in (-1, 1.5, True):
        with pytest.raises(ValueError, match="delay must be an integer >= 0"):
            law(delay=delay)
    with pytest.raises(ValueError, match=r"memory .* must exceed the period"):
        law(memory=DT)
    with pytest.raises(ValueError, match=r"UniformParams\.excitation_samples must be an integer"):
        law(excitation_samples=0)  # the estimator's check, named as the law's field
    with pytest.raises(ValueError, match="b must be"):
        UniformParams(dt=DT, K_m=K_M, b=0.0, k_min=1.0, k_max=1e5)
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match=r"UniformParams\.reset_ratio must be"):
            law(reset_ratio=bad)
    assert law(reset_ratio=math.inf).estimator.reset_ratio == math.inf  # never resets
    for bad in (0.0, -10.0, math.inf):
        with pytest.raises(ValueError, match=r"UniformParams\.a must be a number > 0"):
            law(a=bad)
    assert ratio_bound(law(a=A, tau=0.001)) == 1.0  # 400 times the gains: unstable at r = 1


def test_uniformity_5_decades_on_a_sample_of_its_grid():
    """The claims of the campaign (docs/uniformity.md), on 6 of its 100 stiffnesses and
    every jump: stable; without a jump, the settling time within a factor 2, overshoot
    under 10%, steady error under 1%; after a jump, back within 2% within twice the
    no-jump settling time."""
    spec = load_campaign("uniformity-5-decades")
    all_runs = spec.runs()
    grid = sorted(set(all_runs["environment.k_en"]))
    chosen = [grid[i] for i in (0, 20, 40, 60, 80, 99)]
    mine = (all_runs["controller"] == "uniform") & all_runs["environment.k_en"].isin(chosen)
    runs = all_runs[mine]
    frame = run_chunk(spec, runs)
    assert len(frame) == 18 and frame["stable"].all()
    plain = frame[frame["environment.jump_ratio"] == 1.0]
    assert plain["settling_time"].max() <= 2.0 * plain["settling_time"].min()
    assert (plain["overshoot"] < 10.0).all()
    assert (plain["steady_state_error"].abs() < 0.1).all()  # lb: 1% of 10
    settled = dict(zip(plain["environment.k_en"], plain["settling_time"], strict=True))
    jump_time = 10.0
    for _, row in frame[frame["environment.jump_ratio"] != 1.0].iterrows():
        recovery = max(0.0, row["settling_time"] - jump_time)
        assert recovery <= 2.0 * settled[row["environment.k_en"]]


@pytest.mark.parametrize("k_e", [3.0, 300.0])
def test_the_scheduled_stiffness_errs_on_the_stiff_side(k_e):
    """(U2) takes the estimate's upper bound: on a noisy surface, while the estimate learns
    and after, k_s stays above the true stiffness but for a few samples (the gain never far
    above its design); the lower bound would dip to a third of it."""
    result = run(load("uniform", ["environment.changes=[]", f"environment.k_en={k_e}"]))
    k_s = result["k_s"]
    assert np.min(k_s) > 0.8 * k_e
    assert np.mean(k_s < 0.95 * k_e) < 0.01


def test_an_estimate_no_surface_has_schedules_the_safe_end_not_the_aggressive_one():
    """Issue 26, case 1: 1000 lb/in jumping x100 at constant penetration (the force x100
    within a sample) drove the estimate to -1e5 lb/in, and (U2) clamped its negative upper
    bound to k_min = 1, the largest gains: x_f ran to -783 in, contact lost for 10 s. Now
    the estimator resets its covariance on a force its model cannot explain (990 lb against
    10 predicted): within 20% of the new 1e5 lb/in from 10 ms after the jump (without the
    reset, off by 7 times and below 0), the command within 0.1 in (0.68 without), contact
    back within 1 s (the servo's own ringing on 1e5 lb/in lifts the tool off: 0.53 s; the
    PI alone, 3.1 s). An upper bound below 0 schedules k_max; a negative estimate whose
    upper bound is positive (a soft surface's, wandering by its noise) is a soft surface:
    k_min at most."""
    from compliant.scenarios import load, run

    sets = ["environment.changes=[]", "duration=20.0", "environment.k_en=1000"]
    sets += ["environment.jump_ratio=100.0", "environment.jump_time=10.0"]
    sets += ["environment.keep_force=false"]
    after = slice(10010, 10150)  # 10.01 to 10.15 s
    r = run(load("uniform", sets))
    assert np.max(np.abs(r["k_e_hat"][after] / 1e5 - 1.0)) < 0.2
    assert np.max(np.abs(r["x_f"])) < 0.1
    lost = (r["F"] <= 0) & (r["t"] > 10.0)
    assert lost.sum() * 0.001 < 1.0 and abs(r["F"][-1] - 10.0) < 0.1
    plain = run(load("uniform", [*sets, "controller.reset_ratio=1e9"]))
    assert np.min(plain["k_e_hat"]) < 0 and np.max(np.abs(plain["x_f"])) > 0.5
    for told, held in ((law(), 1e5), (law(a=A), 1e5 / ratio_bound(law(a=A)))):
        c = Uniform(told)  # a force that falls as the tool moves in: a negative stiffness
        for i in range(200):
            c.step(10.0, 5.0 - 100.0 * 1e-4 * i, 1e-4 * i, 0.1)
        s = c.state  # the last k_s held, never below k_max (k_max / R told the servo's a)
        assert s.k_e_hat + 2.0 * s.k_e_sigma < 0 and s.k_s == held


ISSUE_26 = ["environment.changes=[]", "duration=20.0"]


def test_a_jump_at_a_10_ms_period_is_followed_in_the_estimates_own_time():
    """Issue 26, case 2: 10 lb/in jumping x100 at 10 s, control at 10 ms with one sample
    of delay. A memory of 200 samples (2 s at 10 ms) left the gains of the soft surface on
    the stiff one long enough to go unstable; a memory in seconds (0.2 s at any period)
    follows it: stable, and the setpoint held."""
    sets = ["environment.k_en=10", "environment.jump_ratio=100.0", "environment.jump_time=10.0"]
    r = run(load("uniform", [*ISSUE_26, *sets, "dt=0.01", "sensor.delay=1"]))
    verdict = r.summary()["verdict"]
    assert verdict["stable"] and verdict["reached"], verdict["problems"]
    assert np.max(np.abs(r["F"][r.t > 10.0] - 10.0)) < 0.5
    assert law(memory=0.2).estimator.lam == pytest.approx(0.995)  # 1 ms: as before
    assert UniformParams(dt=0.01, K_m=K_M, b=B, k_min=1.0, k_max=1e5).estimator.lam == 0.95


def test_without_sensor_noise_a_soft_contact_is_learnt_from_the_forces_rise():
    """Issue 26, case 4: on 1 lb/in without sensor noise the force stayed below the
    estimator's contact threshold (0.1 lb) for the whole run at k_max's small gains, and
    reached 0.05 lb of 10 in 20 s. A force that rises with the position sample after
    sample is a contact at any level: the estimate learns, the setpoint is reached."""
    r = run(load("uniform", [*ISSUE_26, "environment.k_en=1", "sensor.noise_std=0.0"]))
    verdict = r.summary()["verdict"]
    assert verdict["stable"] and verdict["reached"], verdict["problems"]
    assert r["k_s"][-1] < 2.0  # the soft surface, learnt
    assert r.summary()["max_abs_error_second_half"] < 0.1


def test_a_damped_soft_contact_holds_its_force_without_a_limit_cycle():
    """Issue 26, case 3: 1 lb/in with 1000 lb s/in. The proportional part's loop through
    the damper crossed over far beyond what a 1 ms loop one sample late can hold: a
    limit cycle at 166 Hz, +-11%. Scheduled on the damping it identifies (U2c), the law
    keeps that crossover at (pi/6) / ((delay + 1/2) dt): within 3% over the last 2 s."""
    r = run(load("uniform", [*ISSUE_26, "environment.k_en=1", "environment.c_e=1000.0"]))
    verdict = r.summary()["verdict"]
    assert verdict["stable"] and verdict["reached"], verdict["problems"]
    tail = r["F"][r.t > 18.0]
    assert np.all(np.abs(tail - 10.0) < 0.3), (tail.min(), tail.max())
    c = r["c_e_hat"][r.t > 2.0]
    assert np.median(c) > 300.0  # the damping, identified (1000 while moving in, 0 out)
    crossover = 0.8 * B * np.maximum(r["c_e_hat"], 0.0) / r["k_s"]
    assert np.all(crossover <= (math.pi / 6) / (1.5 * DT) * (1 + 1e-12))


def _sampled_stable(k_e, r, dt, delay):
    """compliant.analysis's sampled loop on the law's gains frozen at ``k_s = k_e / r``."""
    p = UniformParams(dt=dt, K_m=K_M, b=B, k_min=1.0, k_max=1e5)
    k_s = k_e / r
    law_s = Linearisation(*pid_fraction(p.kappa / k_s, 1.0 / (p.tau * p.g(k_s)), 0, 1), "", "")
    return np.max(np.abs(sampled_poles(SERVO, law_s, k_e, dt, delay=delay))) < 1.0


@pytest.mark.parametrize("dt", [0.001, 0.002, 0.005, 0.01])
@pytest.mark.parametrize("delay", [0, 1, 2])
def test_the_sampled_loop_tolerates_the_stiffness_ratio_docs_uniformity_states(dt, delay):
    """docs/uniformity.md: on the paper's servo, the sampled loop with the gains frozen at
    ``k_s = k_e / r`` is stable for ``r`` up to ``0.69 / ((1 + 2 delay) dt)`` at least
    (up to 12% more on stiff surfaces at long periods), whatever the stiffness, and so for
    every ``r <= 1``, where (U2) schedules on data consistent with the surface (its upper
    bound: ``k_s >= k_e``); unstable beyond. Found by bisection on compliant.analysis's
    poles at 1, 1e3 and 1e5 lb/in."""
    stated = 0.69 / ((1 + 2 * delay) * dt)
    for k_e in (1.0, 1e3, 1e5):
        assert all(_sampled_stable(k_e, r, dt, delay) for r in (1e-5, 1e-2, 1.0))
        lo, hi = 0.0, 6.0  # log10 r
        for _ in range(25):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if _sampled_stable(k_e, 10**mid, dt, delay) else (lo, mid)
        assert 0.99 * stated <= 10**lo <= 1.13 * stated
    told = UniformParams(dt=dt, K_m=K_M, b=B, a=A, k_min=1.0, k_max=1e5, delay=delay)
    assert 0.99 * stated <= ratio_bound(told) <= 1.13 * stated  # what (U2h) holds above


@pytest.mark.parametrize("dt", [0.001, 0.002, 0.005, 0.01])
def test_sliding_onto_a_material_100_times_stiffer_is_stable_and_reached(dt):
    """Issue 26, case 5: 100 lb/in turning 100 times stiffer at 10 s at the same depth (not
    force-continuous): the force is x100 within a sample (999.9 lb against 10), which no
    controller can answer before it happens; the verdict allows the surface's own jump
    (``force_jump``, 100 here) and judges the loop on what it does after. The recovery (U4)
    takes the command along a 0.2 s path to where the new surface gives 10 lb: contact
    never lost, back within 5% in 1.94, 2.08, 2.09 and 2.07 s at 1, 2, 5 and 10 ms (issue
    26 asks 2 s). Without the path, the PI alone lost contact for 0.44 s, back in 2.51 s."""
    sets = ["environment.k_en=100", "environment.jump_ratio=100.0", "environment.jump_time=10.0"]
    sets += ["environment.keep_force=false", f"dt={dt}"]
    r = run(load("uniform", [*ISSUE_26, *sets]))
    verdict = r.summary()["verdict"]
    assert verdict["stable"] and verdict["reached"], verdict["problems"]
    assert r.meta["force_jump"] == 100.0
    assert np.max(r["F"]) > 10 * 10.0  # beyond the bound of a surface that keeps its force
    assert np.all(r["F"][r.t > 10.0] > 0.0)
    assert np.all(np.abs(r["F"][r.t > 12.1] - 10.0) < 0.5)
    steps = np.abs(np.diff(r["x_f"][r.t > 10.0 + 2 * dt]))
    assert np.max(steps) < 5e-3  # on the path and back on the PI, bumplessly (in)
    if dt == 0.001:
        plain = run(load("uniform", [*ISSUE_26, *sets, "controller.recovery=0.0"]))
        after = plain.t > 10.0
        assert np.sum(plain["F"][after] <= 0.0) * dt > 0.1
        assert np.max(np.abs(plain["F"][plain.t > 12.4] - 10.0)) > 0.5


@pytest.mark.parametrize("ratio", [2.0, 10.0])
def test_a_jump_to_less_than_20_times_the_setpoint_is_left_to_the_pi(ratio):
    """(U4) answers the jumps that throw the tool off the surface; x2 and x10 jumps the PI
    answers without losing contact, and 10 to 80% sooner (x2 from 100 lb/in: 1.10 s against
    1.52 on the path): the run is the PI's, to the bit."""
    sets = ["environment.k_en=100", f"environment.jump_ratio={ratio}"]
    sets += ["environment.jump_time=10.0", "environment.keep_force=false"]
    r = run(load("uniform", [*ISSUE_26, *sets]))
    plain = run(load("uniform", [*ISSUE_26, *sets, "controller.recovery=0.0"]))
    assert r.meta["force_jump"] == ratio
    np.testing.assert_array_equal(r["x_f"], plain["x_f"])


def test_a_filtered_sensor_after_a_jump_keeps_the_gains_of_the_new_surface():
    """10 lb/in turning 1,000 at the same depth, the force read through a 300 rad/s
    filter: its lag looks like a negative damping. After the reset the damping's small
    prior variance (1 lb s/in, the start's) pinned it at 0, the stiffness took the lag's
    blame and fell to 1.5 lb/in on the 1,000 lb/in surface: x_f stepped by 530 in, contact
    lost for 5.8 s. The reset leaves the damping as uncertain as the stiffness: k_s never
    below the new surface's, x_f's steps within 0.01 in, contact kept."""
    sets = ["environment.k_en=10", "environment.jump_ratio=100.0", "environment.jump_time=10.0"]
    sets += ["environment.keep_force=false", "sensor.omega_c=300.0"]
    r = run(load("uniform", [*ISSUE_26, *sets]))
    verdict = r.summary()["verdict"]
    assert verdict["stable"] and verdict["reached"], verdict["problems"]
    after = r.t > 10.0
    assert np.min(r["k_s"][after]) > 0.9 * 1000.0
    assert np.max(np.abs(np.diff(r["x_f"]))) < 0.01
    assert np.all(r["F"][after] > 0.0)


def test_a_strip_crossed_during_the_recovery_hands_back_to_the_pi():
    """100 lb/in, 10,000 from 10 s, 100 again from 10.3 s (a hard strip 0.3 s wide under
    a sliding tool): the path set for the hard surface would hold the command on the soft
    one with no feedback, the force far below its setpoint. The path ends once the force
    is down to the setpoint: within 5% 1.25 s after the strip began (2.21 s held on the
    path)."""
    sets = ["environment.k_en=100", "environment.changes=[[10.0, 10000.0], [10.3, 100.0]]"]
    r = run(load("uniform", [*ISSUE_26, *sets, "environment.keep_force=false"]))
    verdict = r.summary()["verdict"]
    assert verdict["stable"] and verdict["reached"], verdict["problems"]
    assert np.all(np.abs(r["F"][r.t > 11.5] - 10.0) < 0.5)


def test_a_filtered_jump_is_taken_at_its_peak():
    """Through a 1,000 rad/s filter the force of a x100 jump arrives over a few samples:
    the path's depth is set on the largest force until the estimate is confident, not on
    the first sample's (back within 5% in 3.14 s, against 3.97)."""
    sets = ["environment.k_en=100", "environment.jump_ratio=100.0", "environment.jump_time=10.0"]
    sets += ["environment.keep_force=false", "sensor.omega_c=1000.0"]
    r = run(load("uniform", [*ISSUE_26, *sets]))
    verdict = r.summary()["verdict"]
    assert verdict["stable"] and verdict["reached"], verdict["problems"]
    assert np.all(np.abs(r["F"][r.t > 13.5] - 10.0) < 0.5)


def test_a_jump_while_the_force_still_rises_is_left_to_the_pi():
    """(U4) assumes the loop at rest on its setpoint when the surface jumps (the command
    before it then gives the force before it). At 10 ms on 1 lb/in the force is still
    rising at 10 s (0.19 lb of 10, the tool moving in); x100 makes it 19 lb, and a path
    set from that sample ended 3.4 s later on the wrong force. The PI answers such a jump,
    as before: within 5% in 1.4 s."""
    sets = ["environment.k_en=1", "environment.jump_ratio=100.0", "environment.jump_time=10.0"]
    r = run(load("uniform", [*ISSUE_26, *sets, "environment.keep_force=false", "dt=0.01"]))
    verdict = r.summary()["verdict"]
    assert verdict["stable"] and verdict["reached"], verdict["problems"]
    i = np.searchsorted(r.t, 10.0)
    assert r["F"][i - 1] < 1.0 < 10.0 < r["F"][i + 1]  # rising when it jumped
    assert np.all(np.abs(r["F"][r.t > 11.5] - 10.0) < 0.5)


def test_the_paper_pi_beyond_its_stiffness_limit_is_unstable_after_such_a_jump():
    """The verdict's allowance for a surface's jump does not hide a loop that the jump
    destabilises: paper-6.1's PI (stable below 169 lb/in) after 100 -> 10,000 lb/in at the
    same depth oscillates on and is judged unstable."""
    sets = ["environment.changes=[]", "environment.jump_ratio=100.0", "environment.jump_time=2.5"]
    r = run(load("paper-6.1", [*sets, "environment.keep_force=false"]))
    assert r.meta["force_jump"] == 100.0
    assert r.summary()["verdict"]["stable"] is False


@pytest.mark.parametrize("dt", [0.002, 0.005])
def test_after_a_reset_the_damping_is_the_priors_and_the_stiffness_not_below_the_surfaces(dt):
    """100 lb/in turning 10 times stiffer at the same depth at 2 and 5 ms. At rest the
    damping's estimate drifts (204 lb s/in on this undamped surface after 10 s, its prior
    1); the covariance reset kept it as a near-certain guess, so that the stiffness took
    the blame for the force's fall as the tool backed off: -1.4e4 lb/in, (U2) scheduling
    k_s = 18 on the 1000 lb/in surface (a ratio of 56, beyond what 2 ms tolerate), x_f to
    -2.8 in, contact lost for 1 s, unstable (5 ms: k_s 34, contact lost 2.6 s). The reset
    starts the damping from its prior too: k_s stays at the new surface's stiffness or
    above, contact is kept."""
    sets = ["environment.k_en=100", "environment.jump_ratio=10.0", "environment.jump_time=10.0"]
    r = run(load("uniform", [*ISSUE_26, *sets, "environment.keep_force=false", f"dt={dt}"]))
    verdict = r.summary()["verdict"]
    assert verdict["stable"] and verdict["reached"], verdict["problems"]
    after = r.t > 10.0
    assert np.min(r["k_s"][after]) > 0.9 * 1000.0
    assert np.all(r["F"][after] > 0.0)
