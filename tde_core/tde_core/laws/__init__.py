"""The paper's TDE control laws: one TDE core (eq 14), two error spaces
(joint: eq 46; task: eqs 15/22) and two switching terms (sat: eq 47;
adaptive fuzzy: eqs 24-34), in one compiled step (`law.law_step`) for n joints
and m task axes.
`make_law(variant, **params)` builds one."""

from .factory import VARIANTS, default_params, make_batch_law, make_law
from .fuzzy import fuzzy_basis, fuzzy_switching, gaussian_membership
from .law import BatchLaw, Measurement, TDELaw, law_step, planar_law_step
from .ntsm import fractional_power, ntsm_term, rate_factor, sat, sliding_surface, validate_pq
from .switching import AdaptiveFuzzySwitching
from .tde import TimeDelayEstimator

__all__ = [
    "AdaptiveFuzzySwitching",
    "BatchLaw",
    "Measurement",
    "TDELaw",
    "TimeDelayEstimator",
    "VARIANTS",
    "default_params",
    "fractional_power",
    "fuzzy_basis",
    "fuzzy_switching",
    "gaussian_membership",
    "law_step",
    "planar_law_step",
    "make_batch_law",
    "make_law",
    "ntsm_term",
    "rate_factor",
    "sat",
    "sliding_surface",
    "validate_pq",
]
