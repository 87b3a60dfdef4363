"""Every built-in scenario gives the numbers it gave when they were stored.

``tests/data/golden.npz`` holds ``t``, ``F`` and ``x_f`` of every case of every built-in
scenario (a refactor changes no number), and ``max_dF`` and ``max_dx_f``: how far the
case's force and command moved under a 1e-12 relative change of its stiffness and
setpoint (its conditioning). A deliberate change of a law or a model must regenerate it,
in a commit that says why: ``python tools/make_golden.py``.

The tolerance is what another machine's arithmetic may move a run by, no more. Its
rounding differs from ours in the last bit of some operations (another BLAS kernel, SIMD
width, fused multiply-add): over a run, at most the effect of a relative change of
1e-10 of its inputs, 100 times the one measured, so ``100 max_dF`` (``100 max_dx_f`` for
the command); plus 1e-9 of the
run's largest force for MuJoCo's constraint solver, whose iterations stop at a tolerance
(measured: the arm runs moved by 1.1e-9 lbf at 14 lbf from one x86-64 machine to another).
A run whose force depends on rounding has a large ``max_dF`` and fails
``tests/conditioning_test.py``, not this one.
"""

from pathlib import Path

import numpy as np
import pytest

from compliant.scenarios import load, run_cases, simulated_builtins

GOLDEN = np.load(Path(__file__).parent / "data" / "golden.npz")


def _stored(name: str) -> list[str]:
    return sorted({key.split("/")[1] for key in GOLDEN.files if key.split("/")[0] == name})


def tolerance(name: str, i: int, column: str) -> float:
    """The stored case's tolerance on ``column`` (module docstring)."""
    stored = GOLDEN[f"{name}/{i}/{column}"]
    moved = float(GOLDEN[f"{name}/{i}/max_d{column}"])
    return 1e-9 * float(np.max(np.abs(stored))) + 100.0 * moved


def test_every_builtin_has_stored_outputs():
    assert {key.split("/")[0] for key in GOLDEN.files} == set(simulated_builtins())


@pytest.mark.parametrize("name", simulated_builtins())
def test_builtin_scenario_matches_its_stored_outputs(name):
    cases = run_cases(load(name))
    assert [str(i) for i in range(len(cases))] == _stored(name)
    for i, case in enumerate(cases):
        np.testing.assert_array_equal(case.result["t"], GOLDEN[f"{name}/{i}/t"])
        for column in ("F", "x_f"):
            atol = tolerance(name, i, column)
            assert atol < 1e-6, f"{name}/{i}: its stored conditioning leaves no test"
            stored = GOLDEN[f"{name}/{i}/{column}"]
            np.testing.assert_allclose(case.result[column], stored, rtol=0, atol=atol)
