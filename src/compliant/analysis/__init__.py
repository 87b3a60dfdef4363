"""Pure analysis: characteristic polynomials, Routh-Hurwitz, the paper's stability
conditions, stiffness limits in continuous and sampled time, root loci over the
stiffness, identification from a step and gain design. Numbers in, numbers out: nothing
here runs a simulation (the tests cross-check against simulation).
"""

from .conditions import Condition, beta_max, paper_conditions
from .identify import (
    PIDesign,
    StepFit,
    design_adaptive_pi,
    design_beta,
    design_from_step,
    identify_step,
)
from .limits import (
    K_E_RANGE,
    k_e_max,
    k_e_max_continuous,
    k_e_max_sampled,
    stable_continuous,
    stable_sampled,
)
from .loop import (
    AnalysisError,
    Linearisation,
    characteristic,
    contact_polynomials,
    linearise,
    poles,
    sampled_loop_matrix,
    sampled_poles,
)
from .rlocus import RootLocus, asymptotes, root_locus_map
from .routh import RouthResult, routh, routh_array
from .summary import stability_summary

__all__ = [
    "K_E_RANGE",
    "AnalysisError",
    "Condition",
    "Linearisation",
    "PIDesign",
    "RootLocus",
    "RouthResult",
    "StepFit",
    "asymptotes",
    "beta_max",
    "characteristic",
    "contact_polynomials",
    "design_adaptive_pi",
    "design_beta",
    "design_from_step",
    "identify_step",
    "k_e_max",
    "k_e_max_continuous",
    "k_e_max_sampled",
    "linearise",
    "paper_conditions",
    "poles",
    "root_locus_map",
    "routh",
    "routh_array",
    "sampled_loop_matrix",
    "sampled_poles",
    "stability_summary",
    "stable_continuous",
    "stable_sampled",
]
