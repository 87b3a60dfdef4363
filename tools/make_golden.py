"""Store ``t``, ``F`` and ``x_f`` of every case of every built-in scenario (golden_test.py),
and how far each case's force moves under a 1e-12 relative change of its stiffness and
setpoint (``max_dF``, ``max_dx_f``: the conditioning its tolerance is made of).

``python tools/make_golden.py`` stores them all again (after a deliberate change of a law
or a model); ``python tools/make_golden.py --new`` adds the scenarios it lacks and keeps
the stored ones.
"""

import sys
from pathlib import Path

import numpy as np

from compliant.scenarios import load, run_cases, simulated_builtins
from compliant.scenarios.conditioning import conditioning

PATH = Path(__file__).parents[1] / "tests" / "data" / "golden.npz"
out = dict(np.load(PATH)) if "--new" in sys.argv else {}
stored = {key.split("/")[0] for key in out}
for name in sorted(set(simulated_builtins()) - stored):
    for i, case in enumerate(run_cases(load(name))):
        for column in ("t", "F", "x_f"):
            out[f"{name}/{i}/{column}"] = case.result[column]
        checked = conditioning(case.scenario, base=case.result)
        for column in ("max_dF", "max_dx_f"):
            out[f"{name}/{i}/{column}"] = np.array(checked[column])
        print(f"{name}/{i}: max_dF {checked['max_dF']:.3g}", flush=True)
np.savez_compressed(PATH, **out)
