"""The switching (robust) term of the task/joint acceleration command.

SaturationSwitching: K_sw sat(s, Phi), eq 47 in place of sgn (controllers 1, 2).
AdaptiveFuzzySwitching: k + rho s with k = gamma^T psi(s) (eq 26),
rho = a + sigma, and the adaptive laws of eq 34 (controller 3).
"""
from __future__ import annotations

import numpy as np

from .fuzzy import fuzzy_basis
from .ntsm import sat


class SaturationSwitching:
    def __init__(self, k_sw, phi):
        self.k_sw = np.asarray(k_sw, float)
        self.phi = np.asarray(phi, float)

    def reset(self) -> None:
        pass

    def output(self, s, de, rate, dt) -> np.ndarray:
        return self.k_sw * sat(s, self.phi)

    def internals(self) -> dict:
        return {}


class AdaptiveFuzzySwitching:
    """k + rho s (eq 22) with gamma, sigma adapted by eq 34 (explicit Euler over one period).

    gamma: (n, M) consequent centres, one row per task axis; sigma: (n,). A batch of
    B laws adds a leading axis: gamma (B, n, M), sigma (B, n), centres/widths (B, 1, M).
    The output at step k uses gamma, sigma *before* this step's update.

    Projection (not in the paper): after each update sigma is kept in
    [0, sigma_max] and gamma in [-gamma_max, gamma_max]. Eq 34 makes sigma grow
    monotonically (sigma_dot >= 0), so under persistent excitation such as
    measurement noise it grows without bound until the loop's gain destabilises
    it; in the noise-free cases sigma stays far below the default bound, so
    the paper's behaviour is unchanged there.
    """

    def __init__(self, centres, widths, gamma0, a, eta_gamma, eta_sigma, sigma0, sigma_max=np.inf,
                 gamma_max=np.inf):
        self.centres = np.asarray(centres, float)     # (M,) fuzzy sets of s (eq 25)
        self.widths = np.asarray(widths, float)       # (M,)
        self.gamma0 = np.asarray(gamma0, float)       # (n, M)
        self.a = np.asarray(a, float)                 # (n,)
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

    def output(self, s, de, rate, dt) -> np.ndarray:
        """k + rho s; `rate` is (p/q) K |de|^(p/q-1) of eq 34."""
        psi = fuzzy_basis(s, self.centres, self.widths)          # (n, M)
        self.k = np.sum(self.gamma * psi, axis=-1)               # eq 26
        self.rho = self.a + self.sigma                           # rho = a + sigma
        u = self.k + self.rho * s
        # eq 34 (gamma_tilde and sigma_tilde differ from gamma, sigma by constants)
        gamma = self.gamma + dt * (rate * self.eta_gamma * s)[..., None] * psi
        sigma = self.sigma + dt * rate * self.eta_sigma * s * s
        self.gamma = np.clip(gamma, -self.gamma_max[..., None], self.gamma_max[..., None])
        self.sigma = np.clip(sigma, 0.0, self.sigma_max)
        return u

    def internals(self) -> dict:
        return {"fuzzy_k": self.k.copy(), "rho": self.rho.copy(), "sigma": self.sigma.copy(),
                "gamma": self.gamma.copy()}
