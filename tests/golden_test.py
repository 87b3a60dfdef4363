"""Every built-in scenario gives the numbers it gave when they were stored.

``tests/data/golden.npz`` holds ``t``, ``F`` and ``x_f`` of every case of every built-in
scenario, as the code computed them before the control stage and the shared plant models
(a refactor changes no number). A deliberate change of a law or a model must regenerate
it, in a commit that says why: ``python tools/make_golden.py``.
"""

from pathlib import Path

import numpy as np
import pytest

from compliant.scenarios import load, run_cases, simulated_builtins

GOLDEN = np.load(Path(__file__).parent / "data" / "golden.npz")


def _stored(name: str) -> list[str]:
    return sorted({key.split("/")[1] for key in GOLDEN.files if key.split("/")[0] == name})


def test_every_builtin_has_stored_outputs():
    assert {key.split("/")[0] for key in GOLDEN.files} == set(simulated_builtins())


@pytest.mark.parametrize("name", simulated_builtins())
def test_builtin_scenario_matches_its_stored_outputs(name):
    cases = run_cases(load(name))
    assert [str(i) for i in range(len(cases))] == _stored(name)
    for i, case in enumerate(cases):
        for column in ("t", "F", "x_f"):
            stored = GOLDEN[f"{name}/{i}/{column}"]
            np.testing.assert_allclose(case.result[column], stored, rtol=0, atol=1e-9)
