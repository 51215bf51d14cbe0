"""The switching (robust) term of the task/joint acceleration command, per axis.

sat: K_sw sat(s, Phi), eq 47 in place of sgn (controllers 1, 2).
adaptive fuzzy: k + rho s with k = gamma^T psi(s) (eq 26), rho = a + sigma,
and the adaptive laws of eq 34 (controller 3).

Projection (not in the paper): after each update sigma is kept in
[0, sigma_max] and gamma in [-gamma_max, gamma_max]. Eq 34 makes sigma grow
monotonically (sigma_dot >= 0), so under persistent excitation such as
measurement noise it grows without bound until the loop's gain destabilises
it; in the noise-free cases sigma stays far below the default bound, so the
paper's behaviour is unchanged there.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..jit import njit
from .fuzzy import fuzzy_basis_kernel, fuzzy_switching_kernel
from .ntsm import sat_kernel


@njit
def sat_switching(s: float, k_sw: float, phi: float) -> float:
    """K_sw sat(s, Phi), eqs 12/46/47, one axis."""
    return k_sw * sat_kernel(s, phi)


@njit
def adaptive_fuzzy_switching(
    s: float,
    rate: float,
    dt: float,
    gamma: np.ndarray,
    sigma: float,
    centres: np.ndarray,
    widths: np.ndarray,
    psi: np.ndarray,
    a: float,
    eta_gamma: float,
    eta_sigma: float,
    sigma_max: float,
    gamma_max: float,
) -> tuple[float, float, float, float]:
    """k + rho s of eq 22 for one axis, then eq 34 (explicit Euler over dt) with projection.

    `rate` is (p/q) K |de|^(p/q-1) of eq 34. The output uses gamma and sigma *before* this step's
    update; gamma (M,) is updated in place, psi (M,) is scratch. Returns (u, k, rho, new sigma)."""
    fuzzy_basis_kernel(s, centres, widths, psi)
    k = fuzzy_switching_kernel(gamma, psi)  # eq 26
    rho = a + sigma  # rho = a + sigma
    u = k + rho * s
    # eq 34 (gamma_tilde and sigma_tilde differ from gamma, sigma by constants)
    g = dt * (rate * eta_gamma * s)
    for j in range(psi.shape[0]):
        gamma[j] = min(max(gamma[j] + g * psi[j], -gamma_max), gamma_max)
    sigma = min(max(sigma + dt * rate * eta_sigma * s * s, 0.0), sigma_max)
    return u, k, rho, sigma


class AdaptiveFuzzySwitching:
    """The adaptive fuzzy term with its state (gamma (n, M), sigma (n,)), for studying it alone;
    the laws run `adaptive_fuzzy_switching` inside their compiled step."""

    def __init__(
        self,
        centres: ArrayLike,
        widths: ArrayLike,
        gamma0: ArrayLike,
        a: ArrayLike,
        eta_gamma: ArrayLike,
        eta_sigma: ArrayLike,
        sigma0: ArrayLike,
        sigma_max: ArrayLike = np.inf,
        gamma_max: ArrayLike = np.inf,
    ) -> None:
        self.centres = np.asarray(centres, float)  # (M,) fuzzy sets of s (eq 25)
        self.widths = np.asarray(widths, float)  # (M,)
        self.gamma0 = np.asarray(gamma0, float)  # (n, M)
        self.a = np.asarray(a, float)  # (n,)
        self.eta_gamma = np.asarray(eta_gamma, float)
        self.eta_sigma = np.asarray(eta_sigma, float)
        self.sigma0 = np.asarray(sigma0, float)
        self.sigma_max = np.broadcast_to(np.asarray(sigma_max, float), self.a.shape).copy()
        self.gamma_max = np.broadcast_to(np.asarray(gamma_max, float), self.a.shape).copy()
        self.reset()

    def reset(self) -> None:
        self.gamma = self.gamma0.copy()
        self.sigma = self.sigma0.copy()
        self.k = np.zeros_like(self.a)
        self.rho = self.a + self.sigma

    def output(self, s: ArrayLike, de: ArrayLike, rate: ArrayLike, dt: float) -> np.ndarray:
        """k + rho s per axis (de is unused: the rate factor carries it)."""
        s, rate = np.asarray(s, float), np.asarray(rate, float)
        u = np.empty_like(self.a)
        psi = np.empty(self.centres.shape[-1])
        for i in range(self.a.shape[0]):
            u[i], self.k[i], self.rho[i], self.sigma[i] = adaptive_fuzzy_switching(
                float(s[i]),
                float(rate[i]),
                float(dt),
                self.gamma[i],
                float(self.sigma[i]),
                self.centres,
                self.widths,
                psi,
                float(self.a[i]),
                float(self.eta_gamma[i]),
                float(self.eta_sigma[i]),
                float(self.sigma_max[i]),
                float(self.gamma_max[i]),
            )
        return u
