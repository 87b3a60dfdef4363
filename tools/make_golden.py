"""Store ``t``, ``F`` and ``x_f`` of every case of every built-in scenario (golden_test.py)."""

from pathlib import Path

import numpy as np

from compliant.scenarios import load, run_cases, simulated_builtins

out = {}
for name in simulated_builtins():
    for i, case in enumerate(run_cases(load(name))):
        for column in ("t", "F", "x_f"):
            out[f"{name}/{i}/{column}"] = case.result[column]
np.savez_compressed(Path(__file__).parents[1] / "tests" / "data" / "golden.npz", **out)
