"""Arm model (eqs 43-44): structure of M and C, energy, input validation."""

import itertools
import math

import numpy as np
import pytest

from tde_core.integrator import ArmState, rk4_step
from tde_core.model import (
    ArmModel,
    coriolis,
    coriolis_vector,
    forward_dynamics,
    friction,
    gravity,
    inverse_dynamics,
    kinetic_energy,
    mass_matrix,
    potential_energy,
)

GRID = [np.array(p) for p in itertools.product(np.linspace(-math.pi, math.pi, 13), repeat=2)]
MODELS = [ArmModel(), ArmModel(delta_e=0.3)]


@pytest.mark.parametrize("model", MODELS)
def test_mass_matrix_symmetric_positive_definite_on_grid(model):
    for th in GRID:
        M = mass_matrix(model, th)
        assert np.array_equal(M, M.T)
        assert np.all(np.linalg.eigvalsh(M) > 0.0), th


@pytest.mark.parametrize("model", MODELS)
def test_mdot_minus_2c_is_skew_symmetric(model):
    rng = np.random.default_rng(0)
    eps = 1e-6
    for _ in range(50):
        th, dth = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)
        Mdot = (mass_matrix(model, th + eps * dth) - mass_matrix(model, th - eps * dth)) / (2 * eps)
        N = Mdot - 2.0 * coriolis(model, th, dth)
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-7)


def test_christoffel_c_gives_the_papers_c_times_dtheta():
    """Eq 43's C matrix and ours differ, but C(theta, dtheta) dtheta is the same."""
    m = ArmModel(delta_e=0.3)
    rng = np.random.default_rng(1)
    for _ in range(20):
        th, d = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)
        s2, c2 = math.sin(th[1]), math.cos(th[1])
        paper_c = np.array(
            [
                [(-2 * m.delta * s2 + 2 * m.eta * c2) * d[1], (-m.delta * s2 + m.eta * c2) * d[1]],
                [(m.delta * s2 - m.eta * c2) * d[0], 0.0],
            ]
        )
        np.testing.assert_allclose(coriolis(m, th, d) @ d, paper_c @ d, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(coriolis_vector(m, th, d), paper_c @ d, rtol=1e-13, atol=1e-12)


def test_gravity_is_gradient_of_potential():
    m = ArmModel(delta_e=0.2)
    eps = 1e-6
    for th in GRID[::7]:
        grad = [(potential_energy(m, th + eps * e) - potential_energy(m, th - eps * e)) / (2 * eps) for e in np.eye(2)]
        np.testing.assert_allclose(gravity(m, th), grad, atol=1e-7)


def test_table1_lumped_parameters():
    m = ArmModel()
    assert m.alpha == pytest.approx(0.083 + 0.25 + 0.4 + 3.0 + 3.0)
    assert m.beta == pytest.approx(3.4)
    assert m.delta == pytest.approx(3.0) and m.eta == 0.0
    assert m.e1 == pytest.approx(0.5 - 0.083 - 1.0)
    assert m.e2 == pytest.approx(9.81)


def test_energy_conserved_without_friction_and_torque():
    m = ArmModel(Fv1=0, Fc1=0, Fv2=0, Fc2=0)
    state = ArmState(0.0, np.array([0.3, 1.1]), np.array([0.5, -1.0]))

    def energy(s):
        return float(kinetic_energy(m, s.theta, s.dtheta) + potential_energy(m, s.theta))

    e0 = energy(state)
    drift = 0.0
    for _ in range(5000):  # 5 s at 1 kHz
        state = rk4_step(m, state, np.zeros(2), 1e-3)
        drift = max(drift, abs(energy(state) - e0))
    assert drift < 1e-8
    assert np.linalg.norm(state.dtheta) > 0.1  # it really swung


def test_friction_viscous_plus_coulomb_and_zero_at_rest():
    exact = ArmModel(Fv1=2.0, Fc1=3.0, Fv2=4.0, Fc2=5.0, stiction_tolerance=0.0)
    np.testing.assert_allclose(friction(exact, [1.0, -2.0]), [2.0 + 3.0, -8.0 - 5.0])
    np.testing.assert_array_equal(friction(exact, [0.0, 0.0]), [0.0, 0.0])
    smooth = exact.replace(stiction_tolerance=0.01)
    np.testing.assert_allclose(friction(smooth, [1.0, -2.0]), [2.0 + 3.0, -8.0 - 5.0], rtol=1e-4)
    np.testing.assert_array_equal(friction(smooth, [0.0, 0.0]), [0.0, 0.0])
    np.testing.assert_allclose(friction(smooth, [0.01, 0.0]), [0.02 + 3.0 / np.sqrt(2.0), 0.0])


def test_forward_dynamics_inverts_inverse_dynamics_with_disturbance():
    m = ArmModel()
    rng = np.random.default_rng(2)
    for _ in range(20):
        th, d, a, tau_d = (rng.uniform(-2, 2, 2) for _ in range(4))
        tau = inverse_dynamics(m, th, d, a, tau_d)
        np.testing.assert_allclose(forward_dynamics(m, th, d, tau, tau_d), a, atol=1e-11)


def test_batched_dynamics_match_single():
    m = ArmModel()
    rng = np.random.default_rng(3)
    th, d, tau = rng.uniform(-2, 2, (3, 5, 2))
    batch = forward_dynamics(m, th, d, tau)
    for i in range(5):
        np.testing.assert_allclose(batch[i], forward_dynamics(m, th[i], d[i], tau[i]), rtol=0, atol=0)


@pytest.mark.parametrize("field", ["l1", "l2", "lc1", "lce", "I1", "Ie", "m1", "me"])
@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_non_positive_parameter_is_rejected_by_name(field, bad):
    with pytest.raises(ValueError, match=rf"{field} must be > 0 \(valid range: \(0, inf\)\)"):
        ArmModel(**{field: bad})


@pytest.mark.parametrize("field", ["l1", "m1", "delta_e", "Fv1", "g"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_parameter_is_rejected_by_name(field, bad):
    with pytest.raises(ValueError, match=rf"{field} must be finite"):
        ArmModel(**{field: bad})


@pytest.mark.parametrize("field", ["Fv1", "Fc1", "Fv2", "Fc2", "g"])
def test_negative_friction_or_gravity_is_rejected(field):
    with pytest.raises(ValueError, match=rf"{field} must be >= 0"):
        ArmModel(**{field: -0.1})


def test_non_numeric_parameter_is_rejected():
    with pytest.raises(ValueError, match=r"m1 must be a real number"):
        ArmModel(m1="heavy")
    with pytest.raises(ValueError, match=r"l1 must be a real number"):
        ArmModel(l1=[1.0, 2.0])
