"""Store ``t``, ``F`` and ``x_f`` of every case of every built-in scenario (golden_test.py).

``python tools/make_golden.py`` stores them all again (after a deliberate change of a law
or a model); ``python tools/make_golden.py --new`` adds the scenarios it lacks and keeps
the stored ones.
"""

import sys
from pathlib import Path

import numpy as np

from compliant.scenarios import load, run_cases, simulated_builtins

PATH = Path(__file__).parents[1] / "tests" / "data" / "golden.npz"
out = dict(np.load(PATH)) if "--new" in sys.argv else {}
stored = {key.split("/")[0] for key in out}
for name in sorted(set(simulated_builtins()) - stored):
    for i, case in enumerate(run_cases(load(name))):
        for column in ("t", "F", "x_f"):
            out[f"{name}/{i}/{column}"] = case.result[column]
np.savez_compressed(PATH, **out)
