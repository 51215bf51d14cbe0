"""The paper's TDE control laws: one TDE core (eq 14), two error spaces
(joint: eq 46; task: eqs 15/22) and two switching terms (sat: eq 47;
adaptive fuzzy: eqs 24-34). `make_law(variant, **params)` builds one."""
from .factory import VARIANTS, default_params, make_batch_law, make_law
from .fuzzy import fuzzy_basis, fuzzy_switching, gaussian_membership
from .law import Measurement, TDELaw
from .ntsm import fractional_power, ntsm_term, rate_factor, sat, sliding_surface, validate_pq
from .spaces import JointSpace, TaskSpace
from .switching import AdaptiveFuzzySwitching, SaturationSwitching
from .tde import TimeDelayEstimator

__all__ = [
    "AdaptiveFuzzySwitching", "JointSpace", "Measurement", "SaturationSwitching", "TDELaw", "TaskSpace",
    "TimeDelayEstimator", "VARIANTS", "default_params", "fractional_power", "fuzzy_basis", "fuzzy_switching",
    "gaussian_membership", "make_batch_law", "make_law", "ntsm_term", "rate_factor", "sat", "sliding_surface", "validate_pq",
]
