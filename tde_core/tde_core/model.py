"""The 2-DOF planar arm of the paper (section 4.1, eqs 42-44, Table 1).

Pinocchio/MuJoCo style: `ArmModel` holds parameters only (immutable); the
dynamics are plain functions of (model, theta, dtheta, ...).

Angles: theta1 from the x axis, theta2 relative to link 1, both counter-
clockwise; gravity acts along -y (G in eq 43 has cos(theta1)).

Note on C (eq 43): the paper's C(theta, dtheta) gives the right vector
C(theta, dtheta) dtheta, but its first row splits the terms so that
dM/dt - 2C is not skew-symmetric. The code uses the Christoffel-symbol form
(Slotine & Li), which gives the *same* vector C dtheta for every state, and
makes dM/dt - 2C skew-symmetric (the passivity property).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .jit import FloatOrArray, njit, uncompiled
from .linalg import matvec
from .validation import require_finite, require_nonnegative, require_positive


@dataclasses.dataclass(frozen=True)
class ArmModel:
    """Physical parameters of the arm (Table 1 defaults, SI units).

    l1, l2: link lengths [m]; lc1, lce: joint-to-centre-of-mass distances [m];
    I1, Ie: link inertias about their centres of mass [kg m^2] (Table 1's I_2
    is I_e); m1, me: masses [kg] (me includes the payload); delta_e: offset
    angle of link 2's centre of mass [rad]; Fv*, Fc*: viscous [N m s/rad] and
    Coulomb [N m] friction (eq 44); g: gravity [m/s^2]; stiction_tolerance:
    velocity scale v_s [rad/s] of the regularised Coulomb sign (see
    `friction`), 0 for the exact sgn.
    """

    l1: float = 1.0
    l2: float = 1.2
    lc1: float = 0.5
    lce: float = 1.0
    I1: float = 0.083
    Ie: float = 0.4
    m1: float = 1.0
    me: float = 3.0
    delta_e: float = 0.0
    Fv1: float = 10.0
    Fc1: float = 10.0
    Fv2: float = 10.0
    Fc2: float = 10.0
    g: float = 9.81
    stiction_tolerance: float = 0.01

    def __post_init__(self):
        for name in ("l1", "l2", "lc1", "lce", "I1", "Ie", "m1", "me"):
            require_positive(name, getattr(self, name))
        for name in ("Fv1", "Fc1", "Fv2", "Fc2", "g", "stiction_tolerance"):
            require_nonnegative(name, getattr(self, name))
        require_finite("delta_e", self.delta_e)

    def replace(self, **changes: float) -> ArmModel:
        """A copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @property
    def link_lengths(self) -> np.ndarray:
        return np.array([self.l1, self.l2])

    # Lumped parameters below eq 44 (cached: the model is immutable).
    @functools.cached_property
    def alpha(self) -> float:
        return self.I1 + self.m1 * self.lc1**2 + self.Ie + self.me * self.lce**2 + self.me * self.l1**2

    @functools.cached_property
    def beta(self) -> float:
        return self.Ie + self.me * self.lce**2

    @functools.cached_property
    def delta(self) -> float:
        return self.me * self.l1 * self.lce * math.cos(self.delta_e)

    @functools.cached_property
    def eta(self) -> float:
        return self.me * self.l1 * self.lce * math.sin(self.delta_e)

    @functools.cached_property
    def e1(self) -> float:
        return self.m1 * self.l1 * self.lc1 - self.I1 - self.m1 * self.l1**2

    @functools.cached_property
    def e2(self) -> float:
        return self.g / self.l1

    @functools.cached_property
    def params(self) -> ArmParams:
        """The numbers the dynamics kernels take."""
        return ArmParams(
            self.alpha,
            self.beta,
            self.delta,
            self.eta,
            self.e1,
            self.e2,
            self.Fv1,
            self.Fc1,
            self.Fv2,
            self.Fc2,
            self.stiction_tolerance,
        )


class ArmParams(NamedTuple):
    """The numbers the dynamics need (a plain tuple the compiled kernels take): the lumped
    parameters below eq 44, friction (eq 44) and the stiction tolerance."""

    alpha: float
    beta: float
    delta: float
    eta: float
    e1: float
    e2: float
    Fv1: float
    Fc1: float
    Fv2: float
    Fc2: float
    vs: float


# The formulas below are written once, over components: compiled (jit.njit) for floats in the
# kernels, and run uncompiled element-wise on numpy arrays by the array API further down.


@njit
def _coupling_from_trig(mp, c2, s2):
    """(delta cos th2 + eta sin th2, delta sin th2 - eta cos th2)."""
    return mp.delta * c2 + mp.eta * s2, mp.delta * s2 - mp.eta * c2


@njit
def _gravity_from_trig(mp, c1, s1, c2, s2):
    """G(theta) of eq 43 from cos/sin of theta1 and theta2 (cos/sin of theta1 + theta2 by the
    angle-sum identities: two sin/cos pairs per evaluation instead of three)."""
    c12, s12 = c1 * c2 - s1 * s2, s1 * c2 + c1 * s2
    g2 = mp.e2 * (mp.delta * c12 + mp.eta * s12)
    return g2 + (mp.alpha - mp.beta + mp.e1) * mp.e2 * c1, g2


@njit
def _coupling_kernel(mp, th2):
    return _coupling_from_trig(mp, np.cos(th2), np.sin(th2))


@njit
def _mass_from_coupling(mp, m):
    return mp.alpha + 2.0 * m, mp.beta + m, mp.beta


@njit
def _coriolis_from_coupling(h, d1, d2):
    return -h * (2.0 * d1 * d2 + d2 * d2), h * d1 * d1


@njit
def mass_matrix_kernel(mp: ArmParams, th2: FloatOrArray) -> tuple[FloatOrArray, FloatOrArray, float]:
    """(M11, M12, M22) of eq 43."""
    return _mass_from_coupling(mp, _coupling_kernel(mp, th2)[0])


@njit
def coriolis_vector_kernel(
    mp: ArmParams, th2: FloatOrArray, d1: FloatOrArray, d2: FloatOrArray
) -> tuple[FloatOrArray, FloatOrArray]:
    """C(theta, dtheta) dtheta, component-wise."""
    return _coriolis_from_coupling(_coupling_kernel(mp, th2)[1], d1, d2)


@njit
def gravity_kernel(mp: ArmParams, th1: FloatOrArray, th2: FloatOrArray) -> tuple[FloatOrArray, FloatOrArray]:
    """G(theta) of eq 43, component-wise."""
    return _gravity_from_trig(mp, np.cos(th1), np.sin(th1), np.cos(th2), np.sin(th2))


@njit
def friction_kernel(mp: ArmParams, d1: FloatOrArray, d2: FloatOrArray) -> tuple[FloatOrArray, FloatOrArray]:
    """F(dtheta), eq 44: viscous + Coulomb, Fv dtheta + Fc sgn(dtheta).

    The Coulomb sign is regularised as dtheta / sqrt(dtheta^2 + v_s^2) with
    v_s = stiction_tolerance (0.01 rad/s by default; Drake's "stiction
    tolerance" idea): within 0.5 % of sgn beyond 10 v_s = 0.1 rad/s. The
    dynamics stay smooth, so RK4 keeps its 4th order and converges in the
    sub-step count (tests/test_integrator.py). It uses only +, *, / and sqrt,
    which IEEE 754 rounds exactly, so compiled and numpy evaluations agree to
    the bit. With v_s = 0 the exact sgn is used, sgn(0) = 0 (no stiction);
    then a fixed-step integrator converges only at 1st order while a joint
    sticks.
    """
    vs = mp.vs
    if vs > 0.0:
        s1, s2 = d1 / np.sqrt(d1 * d1 + vs * vs), d2 / np.sqrt(d2 * d2 + vs * vs)
    else:
        s1, s2 = np.sign(d1), np.sign(d2)
    return mp.Fv1 * d1 + mp.Fc1 * s1, mp.Fv2 * d2 + mp.Fc2 * s2


@njit
def forward_dynamics_kernel(
    mp: ArmParams,
    th1: FloatOrArray,
    th2: FloatOrArray,
    d1: FloatOrArray,
    d2: FloatOrArray,
    u1: FloatOrArray,
    u2: FloatOrArray,
) -> tuple[FloatOrArray, FloatOrArray]:
    """Joint acceleration of eq 1 for the net input u = tau - tau_d: M^-1 (u - C dtheta - G - F)."""
    c1, s1, c2, s2 = np.cos(th1), np.sin(th1), np.cos(th2), np.sin(th2)
    m, h = _coupling_from_trig(mp, c2, s2)  # shared by M and C
    m11, m12, m22 = _mass_from_coupling(mp, m)
    k1, k2 = _coriolis_from_coupling(h, d1, d2)
    g1, g2 = _gravity_from_trig(mp, c1, s1, c2, s2)
    f1, f2 = friction_kernel(mp, d1, d2)
    r1, r2 = u1 - k1 - g1 - f1, u2 - k2 - g2 - f2  # u - C dtheta - G - F
    inv_det = 1.0 / (m11 * m22 - m12 * m12)
    return (m22 * r1 - m12 * r2) * inv_det, (m11 * r2 - m12 * r1) * inv_det


# Array API (Pinocchio style): theta, dtheta of shape (..., 2), evaluated with numpy by the
# uncompiled kernels above (jit.uncompiled).


def _split(v):
    v = np.asarray(v, float)
    return v[..., 0], v[..., 1]


def mass_matrix(model: ArmModel, theta: ArrayLike) -> np.ndarray:
    """M(theta), eq 43. theta: (..., 2) -> (..., 2, 2)."""
    th2 = np.asarray(theta, float)[..., 1]
    m11, m12, m22 = uncompiled(mass_matrix_kernel)(model.params, th2)
    return np.stack([np.stack([m11, m12], -1), np.stack([m12, np.full_like(th2, m22)], -1)], -2)


def coriolis(model: ArmModel, theta: ArrayLike, dtheta: ArrayLike) -> np.ndarray:
    """C(theta, dtheta) in Christoffel form; C @ dtheta equals eq 43's."""
    _, h = uncompiled(_coupling_kernel)(model.params, np.asarray(theta, float)[..., 1])
    d1, d2 = _split(dtheta)
    return np.stack([np.stack([-h * d2, -h * (d1 + d2)], -1), np.stack([h * d1, 0.0 * d1], -1)], -2)


def coriolis_vector(model: ArmModel, theta: ArrayLike, dtheta: ArrayLike) -> np.ndarray:
    """C(theta, dtheta) dtheta."""
    th2 = np.asarray(theta, float)[..., 1]
    return np.stack(uncompiled(coriolis_vector_kernel)(model.params, th2, *_split(dtheta)), -1)


def gravity(model: ArmModel, theta: ArrayLike) -> np.ndarray:
    """G(theta), eq 43."""
    return np.stack(uncompiled(gravity_kernel)(model.params, *_split(theta)), -1)


def friction(model: ArmModel, dtheta: ArrayLike) -> np.ndarray:
    """F(dtheta), eq 44 (see friction_kernel for the Coulomb sign)."""
    return np.stack(uncompiled(friction_kernel)(model.params, *_split(dtheta)), -1)


def potential_energy(model: ArmModel, theta: ArrayLike) -> FloatOrArray:
    """P(theta) with dP/dtheta = G(theta) (eq 43's G is conservative)."""
    th1, th2 = _split(theta)
    t12 = th1 + th2
    return model.e2 * (
        model.delta * np.sin(t12) - model.eta * np.cos(t12) + (model.alpha - model.beta + model.e1) * np.sin(th1)
    )


def kinetic_energy(model: ArmModel, theta: ArrayLike, dtheta: ArrayLike) -> FloatOrArray:
    """0.5 dtheta^T M(theta) dtheta."""
    return 0.5 * np.einsum("...i,...i->...", np.asarray(dtheta, float), matvec(mass_matrix(model, theta), dtheta))


def inverse_dynamics(
    model: ArmModel, theta: ArrayLike, dtheta: ArrayLike, ddtheta: ArrayLike, disturbance: ArrayLike = 0.0
) -> np.ndarray:
    """tau from eq 1: M ddtheta + C dtheta + G + F + tau_d."""
    return (
        matvec(mass_matrix(model, theta), np.asarray(ddtheta, float))
        + coriolis_vector(model, theta, dtheta)
        + gravity(model, theta)
        + friction(model, dtheta)
        + disturbance
    )


def forward_dynamics(
    model: ArmModel, theta: ArrayLike, dtheta: ArrayLike, torque: ArrayLike, disturbance: ArrayLike = 0.0
) -> np.ndarray:
    """Joint acceleration from eq 1: M^-1 (tau - C dtheta - G - F - tau_d).

    `disturbance` is the external disturbance torque tau_d of eq 1 (it enters
    with a minus sign, as in the paper).
    """
    u = np.asarray(torque, float) - disturbance
    return np.stack(uncompiled(forward_dynamics_kernel)(model.params, *_split(theta), *_split(dtheta), *_split(u)), -1)
