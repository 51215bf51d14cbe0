"""The laws for n joints and m task axes: one compiled step (law_step) over the layout's sizes;
the paper's 2-link arm keeps its numbers bit for bit."""

import hashlib

import numpy as np
import pytest

from tde_core.closed_loop import simulate
from tde_core.kinematics import forward_kinematics, jacobian, jacobian_dot
from tde_core.laws import Measurement, make_law
from tde_core.laws import layout as ly
from tde_core.laws.factory import REDUNDANT_DEFAULTS, REDUNDANT_DESCRIPTIONS, validate_params
from tde_core.laws.spaces import task_space_to_joint
from tde_core.references import circle_3d
from tde_core.scenarios import Scenario
from tde_core.trajectory import circle

# sha256 (first 16 hex digits) of tau, x_true and every internal of a 3 s run (seed 1), made by
# the 2-DOF-only code before the laws took n joints (x86-64 Linux, the pinned numpy and numba):
# the n-axis step gives the paper's arm the same numbers, bit for bit.
DIGESTS_BEFORE = {
    ("joint_ntsm", "1"): "1a29ce47c449be66",
    ("joint_ntsm", "2"): "095bf203bfcccd4e",
    ("joint_ntsm", "3"): "d76d47cf8397a58d",
    ("task_ntsm", "1"): "9680456ef6ec78ee",
    ("task_ntsm", "2"): "fa36f043ad200069",
    ("task_ntsm", "3"): "8bddace90916818e",
    ("afntsm", "1"): "ec569c8a3a87bb3c",
    ("afntsm", "2"): "875ed1c8c48a8b52",
    ("afntsm", "3"): "ccd4413c99eb7389",
}


@pytest.mark.parametrize("variant, case", sorted(DIGESTS_BEFORE))
def test_the_paper_arm_runs_bit_identical_to_the_two_axis_code(variant, case):
    log = simulate(variant, Scenario(case, seed=1), 3.0)
    arrays = [log.tau, log.x_true, *[log.internals[k] for k in sorted(log.internals)]]
    digest = hashlib.sha256(b"".join(np.ascontiguousarray(a, "<f8").tobytes() for a in arrays)).hexdigest()[:16]
    assert digest == DIGESTS_BEFORE[variant, case]


class PlanarThroughProvider:
    """The 2-link arm's estimated kinematics given to the law from outside (the n-joint path), in
    numpy: the closed form of tde_core.kinematics."""

    joints, task_size, space = 2, 2, "task"

    def __init__(self, lengths):
        self.lengths = np.asarray(lengths, float)

    def fill(self, t, theta, dtheta, ref, kin):
        kin[ly.J_HAT : ly.J_HAT + 4] = jacobian(self.lengths, theta).ravel()
        kin[ly.JDOT_DTHETA : ly.JDOT_DTHETA + 2] = jacobian_dot(self.lengths, theta, dtheta) @ dtheta
        return True


@pytest.mark.parametrize("variant", ["task_ntsm", "afntsm"])
def test_kinematics_from_outside_give_the_closed_form_law(variant):
    """The same law through `kinematics` (as an n-joint arm's model gives them) equals the
    closed-form path to rounding."""
    closed = make_law(variant)
    outside = make_law(variant, trajectory=circle(), kinematics=PlanarThroughProvider((1.2, 1.3)), mbar=[0.15, 0.15])
    theta = np.array([0.3, -1.2])
    for k in range(200):
        theta = theta + np.array([1e-3, -2e-3])
        dtheta = np.array([1.0, -2.0])
        meas = Measurement(theta, dtheta, forward_kinematics((1.0, 1.2), theta))
        a, b = closed.update(k * 1e-3, meas), outside.update(k * 1e-3, meas)
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)
    for key, value in closed.internals.items():
        np.testing.assert_allclose(outside.internals[key], value, rtol=1e-12, atol=1e-12, err_msg=key)


def _law_P(n, m, null_gain=0.0, damping=0.0, home=None):
    P = np.zeros(ly.N_PARAMS)
    P[ly.JOINTS], P[ly.AXES], P[ly.NULL_GAIN], P[ly.DLS_DAMPING] = n, m, null_gain, damping
    if home is not None:
        P[ly.HOME : ly.HOME + n] = home
    return P


def _kin(J, jdq):
    kin = np.zeros(ly.N_KIN)
    m, n = J.shape
    kin[ly.J_HAT : ly.J_HAT + m * n] = J.ravel()
    kin[ly.JDOT_DTHETA : ly.JDOT_DTHETA + m] = jdq
    return kin


def test_a_redundant_arm_gets_the_task_acceleration_and_settles_its_null_space():
    rng = np.random.default_rng(4)
    n, m = 7, 3
    J, jdq, a = rng.normal(size=(m, n)), rng.normal(size=m), rng.normal(size=m)
    theta, dtheta, home = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    out = np.zeros(n)
    task_space_to_joint(_law_P(n, m, 25.0, 0.0, home), _kin(J, jdq), theta, dtheta, a, out)
    np.testing.assert_allclose(J @ out + jdq, a, atol=1e-12)  # eq 6: the task gets exactly a
    # the rest of the joint acceleration is the posture term projected on the null space of J
    posture = 25.0 * (home - theta) - 10.0 * dtheta
    pinv = np.linalg.pinv(J)
    np.testing.assert_allclose(out, pinv @ (a - jdq) + (np.eye(n) - pinv @ J) @ posture, atol=1e-11)
    # with the damping the task acceleration is approximate: off by O(lambda^2)
    task_space_to_joint(_law_P(n, m, 25.0, 0.01, home), _kin(J, jdq), theta, dtheta, a, out)
    assert 0 < np.abs(J @ out + jdq - a).max() < 1e-2


def test_square_arms_solve_exactly():
    rng = np.random.default_rng(5)
    for n in (2, 3):
        J, jdq, a = rng.normal(size=(n, n)), rng.normal(size=n), rng.normal(size=n)
        out = np.zeros(n)
        task_space_to_joint(_law_P(n, n), _kin(J, jdq), np.zeros(n), np.zeros(n), a, out)
        np.testing.assert_allclose(out, np.linalg.solve(J, a - jdq), rtol=1e-12)


def test_parameters_take_the_arm_sizes():
    p = validate_params("afntsm", {"mbar": [0.1] * 7, "home": [0.0] * 7}, joints=7, task_axes=3)
    assert p["mbar"].shape == (7,) and p["tau_init"].shape == (7,)
    assert p["K"].tolist() == [0.9] * 3 and p["a"].tolist() == [200.0] * 3  # the paper's, per task axis
    assert p["null_gain"] == 25.0 and p["dls_damping"] == 0.01
    P = ly.pack_params("afntsm", p, 7, 3)
    assert ly.sizes(P) == (7, 3)
    joint = validate_params("joint_ntsm", {"mbar": [0.1] * 7}, joints=7, task_axes=3)
    assert joint["K"].shape == (7,)  # joint space: one axis per joint
    with pytest.raises(ValueError, match="mbar must be given for an arm of 7 joints"):
        validate_params("afntsm", {"home": [0.0] * 7}, joints=7, task_axes=3)
    with pytest.raises(ValueError, match="home must be given"):
        validate_params("task_ntsm", {"mbar": [0.1] * 7}, joints=7, task_axes=3)
    with pytest.raises(ValueError, match="mbar must have shape \\(7,\\)"):
        validate_params("task_ntsm", {"mbar": [0.1] * 6, "home": [0.0] * 7}, joints=7, task_axes=3)
    with pytest.raises(ValueError, match="unknown parameter.*null_gain"):
        validate_params("task_ntsm", {"null_gain": 3.0})  # the paper's arm is not redundant
    with pytest.raises(ValueError, match="task axes <= joints"):
        ly.pack_params("afntsm", p, 2, 3)
    assert set(REDUNDANT_DESCRIPTIONS) == set(REDUNDANT_DEFAULTS) | {"home"}


def test_circle_in_space():
    c = circle_3d(start=(0.4, 0.1, 0.5), normal=(1.0, 0.0, 0.0), radius=0.15, period=10.0)
    t = np.linspace(0.0, 10.0, 1001)
    x, dx, ddx = c.sample(t)
    np.testing.assert_allclose(x[0], (0.4, 0.1, 0.5), atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(x - c.centre, axis=-1), 0.15, rtol=1e-12)
    np.testing.assert_allclose((x - c.centre) @ np.array(c.normal), 0.0, atol=1e-15)  # in its plane
    np.testing.assert_allclose(np.gradient(x, t, axis=0)[1:-1], dx[1:-1], atol=1e-4)
    np.testing.assert_allclose(np.gradient(dx, t, axis=0)[1:-1], ddx[1:-1], atol=1e-4)
    with pytest.raises(ValueError, match="centre or its start point"):
        circle_3d()
    with pytest.raises(ValueError, match="normal must be a non-zero vector"):
        circle_3d(centre=(0, 0, 0), normal=(0, 0, 0))
