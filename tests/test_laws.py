"""Control-law pieces: eqs 11, 14, 24-26, 34, 47, and parameter validation."""

import numpy as np
import pytest

from tde_core.laws import (
    VARIANTS,
    AdaptiveFuzzySwitching,
    Measurement,
    TimeDelayEstimator,
    default_params,
    fractional_power,
    fuzzy_basis,
    fuzzy_switching,
    make_law,
    ntsm_term,
    rate_factor,
    sat,
    sliding_surface,
    validate_pq,
)
from tde_core.laws import layout as ly

CENTRES = np.array([-0.04, -0.02, 0.0, 0.02, 0.04])
WIDTHS = np.full(5, 0.02)


def test_fractional_power_keeps_sign():
    x = np.array([-8.0, -1e-6, 0.0, 1e-6, 8.0])
    y = fractional_power(x, 5 / 3)
    np.testing.assert_array_equal(np.sign(y), np.sign(x))
    np.testing.assert_allclose(y[[0, 4]], [-32.0, 32.0])
    np.testing.assert_allclose(fractional_power(-27.0, 1 / 3), -3.0)


def test_sliding_surface_and_ntsm_term():
    e, de, K = np.array([0.1, -0.2]), np.array([-8.0, 1.0]), np.array([0.9, 0.9])
    np.testing.assert_allclose(sliding_surface(e, de, K, 5, 3), e + K * np.array([-32.0, 1.0]))
    np.testing.assert_allclose(ntsm_term(de, K, 5, 3), 0.6 / 0.9 * np.array([-2.0, 1.0]))
    assert np.all(rate_factor(np.array([-1.0, 1.0]), K, 5, 3) > 0)


def test_sat_eq47():
    phi = np.array([0.04, 0.04])
    np.testing.assert_allclose(sat(np.array([0.02, -0.02]), phi), [0.5, -0.5])
    np.testing.assert_array_equal(sat(np.array([0.04, -3.0]), phi), [1.0, -1.0])
    np.testing.assert_array_equal(sat(np.array([0.0, 1e9]), phi), [0.0, 1.0])


@pytest.mark.parametrize(
    "p, q",
    [
        (3, 3),
        (7, 3),
        (4, 3),
        (5, 2),
        (-5, 3),
        (5, 0),
        (5.5, 3),
        (1, 1),
        (9, 5.0001),
        (None, 3),
        ("abc", 3),
        (5, float("inf")),
        (True, 3),
    ],
)
def test_invalid_p_q_rejected(p, q):
    with pytest.raises(ValueError, match=r"(positive odd integer|p/q must lie in \(1, 2\))"):
        validate_pq(p, q)


@pytest.mark.parametrize("p, q", [(5, 3), (7, 5), (9, 7), (5.0, 3.0)])
def test_valid_p_q_accepted(p, q):
    assert validate_pq(p, q) == (int(p), int(q))


def test_fuzzy_output_is_convex_combination_of_gamma():
    rng = np.random.default_rng(0)
    for _ in range(200):
        gamma = rng.normal(0, 10, 5)
        s = rng.normal(0, 0.05)
        psi = fuzzy_basis(s, CENTRES, WIDTHS)
        assert np.all(psi >= 0) and psi.sum() == pytest.approx(1.0)
        k = fuzzy_switching(s, gamma, CENTRES, WIDTHS)
        assert gamma.min() - 1e-12 <= k <= gamma.max() + 1e-12


def test_fuzzy_output_is_odd_for_symmetric_sets():
    gamma = np.array([-10.0, -5.0, 0.0, 5.0, 10.0])
    s = np.linspace(-0.2, 0.2, 101)
    k = fuzzy_switching(s, gamma, CENTRES, WIDTHS)
    np.testing.assert_allclose(k, -k[::-1], atol=1e-12)
    assert abs(fuzzy_switching(0.0, gamma, CENTRES, WIDTHS)) < 1e-15
    assert np.all(np.diff(k) > 0)  # same sign as s, increasing (rule base eq 24)


def test_fuzzy_basis_stays_finite_far_outside_every_set():
    psi = fuzzy_basis(np.array([1e3, -1e3]), CENTRES, WIDTHS)
    np.testing.assert_allclose(psi, [[0, 0, 0, 0, 1], [1, 0, 0, 0, 0]])


def _afntsm_switching():
    return AdaptiveFuzzySwitching(
        CENTRES,
        WIDTHS,
        np.tile([-10.0, -5.0, 0.0, 5.0, 10.0], (2, 1)),
        np.array([200.0, 200.0]),
        np.array([10.0, 10.0]),
        np.array([200.0, 200.0]),
        np.zeros(2),
    )


@pytest.mark.parametrize("s", [np.array([0.01, -0.03]), np.array([-0.002, 0.05])])
def test_adaptive_laws_move_gamma_and_sigma_to_lower_V(s):
    """Eq 34: with s fixed, the next output k + rho s pushes harder against s,
    so s^T (eps - k - rho s) in dV/dt (eq 23) decreases."""
    sw = _afntsm_switching()
    rate = rate_factor(np.array([0.3, -0.2]), np.array([0.9, 0.9]), 5, 3)
    u0 = sw.output(s, None, rate, 1e-3)
    g0, sig0 = sw.gamma.copy(), sw.sigma.copy()
    u1 = sw.output(s, None, rate, 1e-3)
    assert np.all(s * u1 > s * u0)
    assert np.all(sw.sigma > sig0 - 1e-15) and np.all(sig0 > 0)  # sigma_dot = ... s^2 >= 0
    psi = fuzzy_basis(s, CENTRES, WIDTHS)
    # gamma moves along +s psi (eq 34), i.e. towards a larger k s
    np.testing.assert_allclose(sw.gamma - g0, 1e-3 * (rate * 10.0 * s)[:, None] * psi, rtol=0, atol=1e-14)


def test_adaptive_projection_bounds_sigma_and_gamma():
    sw = AdaptiveFuzzySwitching(
        CENTRES,
        WIDTHS,
        np.zeros((2, 5)),
        np.ones(2),
        np.full(2, 1e6),
        np.full(2, 1e6),
        np.zeros(2),
        sigma_max=np.full(2, 5.0),
        gamma_max=np.full(2, 3.0),
    )
    for _ in range(100):
        sw.output(np.array([1.0, -1.0]), None, np.ones(2), 1e-3)
    assert np.all(sw.sigma <= 5.0) and np.all(np.abs(sw.gamma) <= 3.0)
    assert np.all(sw.sigma == 5.0)


def test_tde_recovers_constant_H_exactly():
    """Plant Mbar theta_ddot + H = tau (eq 2) with constant H: eq 14 returns H."""
    mbar, L, H = np.array([0.15, 0.15]), 1e-3, np.array([3.7, -1.2])
    est = TimeDelayEstimator(mbar, L)
    rng = np.random.default_rng(0)
    th_prev = th = np.array([0.3, -0.4])
    est.tde_estimate(th)
    tau = rng.normal(0, 5, 2)
    est.record_applied_torque(tau)
    for _ in range(200):
        a = (tau - H) / mbar  # the plant's response to tau over [t_k, t_k+1]
        th_prev, th = th, 2 * th - th_prev + L * L * a  # exact second-difference dynamics
        np.testing.assert_allclose(est.tde_estimate(th), H, rtol=1e-9, atol=1e-9)
        tau = rng.normal(0, 5, 2)
        est.record_applied_torque(tau)


def test_tde_history_at_start_is_rest_with_tau_init():
    est = TimeDelayEstimator(np.array([0.15, 0.15]), 1e-3, tau_init=np.array([1.0, 2.0]))
    np.testing.assert_array_equal(est.tde_estimate(np.array([0.5, 0.5])), [1.0, 2.0])


def test_unknown_variant_lists_the_valid_ones():
    with pytest.raises(ValueError, match="variant must be one of joint_ntsm, task_ntsm, afntsm; got 'pid'"):
        make_law("pid")


@pytest.mark.parametrize(
    "variant, params, message",
    [
        ("afntsm", {"p": 7, "q": 3}, r"p/q must lie in \(1, 2\)"),
        ("task_ntsm", {"phi": [0.04, 0.0]}, r"phi must be > 0"),
        ("task_ntsm", {"mbar": [0.15]}, r"mbar must have shape \(2,\)"),
        ("joint_ntsm", {"K": float("nan")}, r"K must be finite"),
        ("afntsm", {"fuzzy_centres": [0, 1, 2, 3, 3]}, r"fuzzy_centres must be strictly increasing"),
        ("afntsm", {"eta_sigma": -1.0}, r"eta_sigma must be in \[0, 1e\+06\] element-wise, got \[-1.0, -1.0\]"),
        # upper bounds (factory.UPPER): a typo is refused with the range, never turned into a torque
        ("afntsm", {"mbar": [1e300, 0.15]}, r"mbar must be in \(0, 1000\] element-wise, got \[1e\+300, 0.15\]"),
        ("task_ntsm", {"k_sw": [1e5, 10.0]}, r"k_sw must be in \[0, 10000\] element-wise"),
        ("afntsm", {"gamma0": [-1e6, -5.0, 0.0, 5.0, 10.0]}, r"gamma0 must be in \[-100000, 100000\] element-wise"),
        ("joint_ntsm", {"tau_init": [2e4, 0.0]}, r"tau_init must be in \[-10000, 10000\] element-wise"),
        ("joint_ntsm", {"period": 1.0}, r"period must be > 0 and <= 0.1 \(valid range: \(0, 0.1\]\), got 1.0"),
        ("task_ntsm", {"l1_hat": 1e9}, r"l1_hat must be > 0 and <= 100"),
        ("afntsm", {"p": 101, "q": 99}, r"p and q must be <= 99, got p=101, q=99"),
        ("task_ntsm", {"a": 1.0}, r"unknown parameter\(s\) for variant task_ntsm: a"),
        ("joint_ntsm", {"elbow": "left"}, r"elbow must be one of up, down"),
        ("task_ntsm", {"velocity_source": "magic"}, r"velocity_source must be one of difference, jacobian"),
        # the projection would clamp these after the first step, silently
        (
            "afntsm",
            {"sigma0": [150.0, 0.0]},
            r"sigma0 must be <= sigma_max .*sigma0 = \[150.0, 0.0\], sigma_max = \[100.0, 100.0\]",
        ),
        ("afntsm", {"sigma0": [5.0, 5.0], "sigma_max": [5.0, 4.0]}, r"sigma0 must be <= sigma_max"),
        (
            "afntsm",
            {"gamma0": [-60.0, -5.0, 0.0, 5.0, 10.0]},
            r"\|gamma0\| must be <= gamma_max .*gamma_max = \[50.0, 50.0\]",
        ),
        ("afntsm", {"gamma_max": [50.0, 8.0]}, r"\|gamma0\| must be <= gamma_max"),
    ],
)
def test_invalid_law_parameters_rejected(variant, params, message):
    with pytest.raises(ValueError, match=message):
        make_law(variant, **params)


def test_paper_gains_are_the_defaults():
    for v in VARIANTS:
        d = default_params(v)
        assert d["mbar"] == [0.15, 0.15] and d["K"] == [0.9, 0.9] and (d["p"], d["q"]) == (5, 3)
        assert (d["l1_hat"], d["l2_hat"]) == (1.2, 1.3)
    assert default_params("task_ntsm")["k_sw"] == [10.0, 10.0] and default_params("task_ntsm")["phi"] == [0.04, 0.04]
    a = default_params("afntsm")
    assert a["eta_gamma"] == [10.0, 10.0] and a["eta_sigma"] == [200.0, 200.0] and a["a"] == [200.0, 200.0]


def test_reset_restores_the_initial_state():
    law = make_law("afntsm")
    m = Measurement(np.array([0.1, 1.0]), np.array([0.2, -0.1]), np.array([1.5, 1.1]))
    first = law.update(0.0, m)
    for k in range(1, 50):
        law.update(k * 1e-3, m)
    law.reset()
    np.testing.assert_array_equal(law.update(0.0, m), first)


@pytest.mark.parametrize("variant", VARIANTS)
def test_flat_internals_name_and_place_every_internal(variant):
    """The flat vector of /tde/diagnostics holds each internal under name_i, with the value the
    internals dict gives; excluded ones are left out."""
    from tde_core.laws.layout import flat_internals

    law = make_law(variant)
    m = Measurement(np.array([0.1, 1.0]), np.array([0.2, -0.1]), np.array([1.5, 1.1]))
    for k in range(5):
        law.update(k * 1e-3, m)
    names, index = flat_internals(variant, exclude=("gamma",))
    values = dict(zip(names, law.internal_values(index)))
    expected = {
        f"{key}_{i}": float(v) for key, vec in law.internals.items() if key != "gamma" for i, v in enumerate(vec)
    }
    assert values == expected and len(names) == len(set(names))
    assert "u_sw_1" in values and not any(n.startswith("gamma") for n in names)
    assert ("fuzzy_k_0" in values) == (variant == "afntsm")


def test_tde_second_difference_with_a_skipped_sample_is_exact_for_constant_acceleration():
    est = TimeDelayEstimator(np.array([0.15, 0.15]), 1e-3)
    a = np.array([2.0, -3.0])
    for t in (0.0, 1e-3, 3e-3, 4e-3):  # the sample at 2 ms was skipped
        est.tde_estimate(0.5 * a * t * t, t)
    np.testing.assert_allclose(est.acceleration, a, rtol=1e-6)


@pytest.mark.parametrize("variant", VARIANTS)
def test_a_law_started_on_a_moving_arm_estimates_no_acceleration_spike(variant):
    """Eq 14's delay line starts from the measured velocity: an arm moving at a constant dtheta
    (a law restarted after a reset, an activation or a fall) gives theta_ddot(t-L) = 0 from the
    first steps on. A delay line at rest gave dtheta / L at the second step, so H_hat, and with
    it the torque, jumped by -Mbar dtheta / L (75 N m here), which the TDE then carried on."""
    dtheta = np.array([0.1, -0.5])
    law = make_law(variant)
    taus = []
    for k in range(4):
        t = k * 1e-3
        taus.append(law.update(t, Measurement(np.array([0.2, 1.0]) + dtheta * t, dtheta, np.array([1.5, 1.1]))))
        np.testing.assert_allclose(law._O[ly.TDE_ACCEL : ly.TDE_ACCEL + 2], 0.0, atol=1e-9)
    assert np.max(np.abs(np.diff(taus, axis=0))) < 5.0, taus


def test_the_tde_delay_line_starts_from_the_measured_velocity():
    dtheta = np.array([0.1, -0.5])
    est = TimeDelayEstimator(np.array([0.15, 0.15]), 1e-3)
    for k in range(3):
        t = k * 1e-3
        est.tde_estimate(np.array([0.2, 1.0]) + dtheta * t, t, dtheta)
        np.testing.assert_allclose(est.acceleration, 0.0, atol=1e-9)
    # at rest the delay line is theta(0) bit for bit, as before
    rest = TimeDelayEstimator(np.array([0.15, 0.15]), 1e-3)
    rest.tde_estimate(np.array([0.2, 1.0]), 0.0, np.zeros(2))
    np.testing.assert_array_equal(rest.D[ly.THETA_1 : ly.THETA_1 + 2], [0.2, 1.0])
    np.testing.assert_array_equal(rest.D[ly.THETA_2 : ly.THETA_2 + 2], [0.2, 1.0])


def test_law_rejects_a_time_that_does_not_increase():
    law = make_law("task_ntsm")
    m = Measurement(np.array([0.1, 1.0]), np.zeros(2), np.array([1.5, 1.1]))
    law.update(0.001, m)
    with pytest.raises(ValueError, match="not after the previous one"):
        law.update(0.001, m)


def test_joint_states_are_matched_by_name_not_index():
    from sensor_msgs.msg import JointState

    from tde_msgs_bridge.contract import joint_state_arrays

    m = JointState()
    m.name, m.position, m.velocity, m.effort = ["extra", "joint2", "joint1"], [9.0, 2.0, 1.0], [0.0, 20.0, 10.0], []
    theta, dtheta, effort = joint_state_arrays(m)
    assert theta.tolist() == [1.0, 2.0] and dtheta.tolist() == [10.0, 20.0] and effort is None
    m.name = ["joint1", "joint1", "joint2"]
    with pytest.raises(ValueError, match="duplicate joint names"):
        joint_state_arrays(m)
    m.name = ["a", "b", "joint2"]
    with pytest.raises(ValueError, match=r"lacks joint\(s\) \['joint1'\]"):
        joint_state_arrays(m)
    with pytest.raises(ValueError, match=r"lacks joint\(s\) \['joint1'\]"):  # asked again: still an error
        joint_state_arrays(m)
    m.name, m.position = ["joint1", "joint2", "extra"], [1.0, float("nan"), 0.0]
    with pytest.raises(ValueError, match="non-finite joint state"):
        joint_state_arrays(m)


def _wire_fields(msg_bytes, msg_type):
    """What a reader gets from serialized bytes, as plain values: every field, recursively, with floats
    by their bit pattern (so NaN equals NaN). Raw CDR bytes cannot be compared: Fast CDR leaves the
    alignment padding uninitialised, so two equal messages may serialize to different bytes."""
    import struct

    from rclpy.serialization import deserialize_message

    def plain(v):
        if hasattr(v, "get_fields_and_field_types"):
            return tuple((f, plain(getattr(v, f))) for f in v.get_fields_and_field_types())
        if isinstance(v, (str, int, bytes)):
            return v
        if isinstance(v, float):
            return struct.pack("<d", v)
        return tuple(plain(x) for x in v)

    return plain(deserialize_message(msg_bytes, msg_type))


def test_a_message_filled_again_equals_a_new_one():
    """The nodes fill one message per topic at every step; what goes out must be what a freshly
    built message would carry (names, stamps, values)."""
    from rclpy.serialization import serialize_message

    from tde_msgs_bridge import contract as c

    def same_on_the_wire(a, b):
        assert type(a) is type(b)
        fa, fb = _wire_fields(serialize_message(a), type(a)), _wire_fields(serialize_message(b), type(b))
        assert fa == fb

    js, pose, cmd = (
        c.joint_state_msg(1, 10**6, [0, 0], [0, 0], [0, 0], names=("a", "b")),
        c.pose_msg(1, 1, [0, 0]),
        c.command_msg([0, 0]),
    )
    for k, v in ((7, [0.1, -0.2]), (1_000_000_123, [3.0, float("nan")])):
        same_on_the_wire(
            c.joint_state_msg(k, 10**6, v, v[::-1], [1.0, 2.0], out=js),
            c.joint_state_msg(k, 10**6, v, v[::-1], [1.0, 2.0]),
        )
        same_on_the_wire(c.pose_msg(k, 10**6, v, out=pose), c.pose_msg(k, 10**6, v))
        same_on_the_wire(c.command_msg(v, out=cmd), c.command_msg(v))
    from builtin_interfaces.msg import Time

    diag = c.diagnostics_msg(Time(sec=1, nanosec=2), ("a_0", "a_1"), [0.5, 1.5])
    for stamp, names, values in (
        (Time(sec=3, nanosec=4), ("a_0", "a_1"), [2.0, 3.0]),
        (Time(sec=5, nanosec=6), ("b_0", "b_1", "c"), [4.0, 5.0, 6.0]),
    ):
        same_on_the_wire(c.diagnostics_msg(stamp, names, values, out=diag), c.diagnostics_msg(stamp, names, values))
    with pytest.raises(ValueError, match="2 diagnostic values for 3 names"):
        c.diagnostics_msg(Time(), ("a", "b", "c"), [1.0, 2.0])
    fresh = _wire_fields(serialize_message(c.command_msg([1.0, 2.0])), type(cmd))
    assert fresh != _wire_fields(serialize_message(c.command_msg([1.0, 2.5])), type(cmd))  # the comparison can fail
    assert list(js.name) == list(c.JOINT_NAMES)


@pytest.mark.parametrize("offset", [(2 * np.pi, 0.0), (0.0, -2 * np.pi), (4 * np.pi, 2 * np.pi)])
def test_joint_space_error_is_wrapped_for_an_arm_turned_full_revolutions(offset):
    """e_theta = theta_d - theta is an angle: an arm that has turned a full revolution is on its
    reference, so joint_ntsm commands what it commands for the same pose without the turn."""
    plain, turned = make_law("joint_ntsm"), make_law("joint_ntsm")
    theta, dtheta = np.array([0.1, -1.3]), np.array([0.2, -0.1])
    for k in range(20):
        t = k * 1e-3
        th = theta + dtheta * t
        tau = plain.update(t, Measurement(th, dtheta))
        tau_turned = turned.update(t, Measurement(th + np.array(offset), dtheta))
        np.testing.assert_allclose(tau_turned, tau, rtol=1e-6, atol=1e-6)
        e = turned.internals["e"]
        assert np.all((-np.pi < e) & (e <= np.pi))
        np.testing.assert_allclose(e, plain.internals["e"], rtol=0, atol=1e-12)


def test_wrap_angle_is_into_minus_pi_pi_and_leaves_angles_inside_untouched():
    from tde_core.laws.spaces import wrap_angle

    assert wrap_angle(np.pi) == np.pi and wrap_angle(-np.pi) == np.pi
    assert wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2)
    for e in (0.1, -3.0, 3.14159, 1e-300):
        assert wrap_angle(e) == e  # bit for bit: the paper's runs keep their numbers


def _held_pose_run(variant, every, duration=20.0, velocity_source="difference", jitter=0, stamped=True, seed=1):
    """MAX ||x_d - x|| over t in [10, 20] s (NaN once the loop diverged) with the pose taken every
    `every` states and repeated in between (a tracker at 1000/every Hz read with sync:=latest),
    stepped by hand as the graph does. Each pose reaches the law 0..`jitter` states after it was
    taken (latency jitter), with its stamp when `stamped` (else the law knows only the state's time)."""
    from tde_core.closed_loop import make_plant_and_law
    from tde_core.laws import Measurement
    from tde_core.scenarios import Scenario

    rng = np.random.default_rng(seed)
    plant, law = make_plant_and_law(variant, Scenario(), {"velocity_source": velocity_source})
    worst, held, held_t, in_flight = 0.0, None, None, []
    for k in range(int(round(duration / plant.period)) + 1):
        out = plant.output()
        if k % every == 0:
            in_flight.append((k + int(rng.integers(0, jitter + 1)), out.x_measured.copy(), out.t))
        while in_flight and in_flight[0][0] <= k:
            _, held, held_t = in_flight.pop(0)
        if held is None:  # the first pose is late: the controller waits for it (sync:=latest)
            plant.advance(np.zeros(2))
            continue
        tau = law.update(out.t, Measurement(out.theta, out.dtheta, held, held_t if stamped else None))
        if out.t >= 10.0:
            error = float(np.hypot(*(law.reference[:2] - out.x_true)))
            worst = error if not np.isfinite(error) else max(worst, error)
            if not np.isfinite(worst):
                return worst
        plant.advance(tau)
    return worst


def test_a_tracker_slower_than_the_control_rate_keeps_the_velocity_difference_sound():
    """A 200 Hz pose repeated for 5 states: the backward difference over 1 ms spiked (afntsm MAX
    100.2 mm against 3.6 mm with a 1 kHz pose, nominal case); differenced between distinct poses it
    is 4.1 mm, within 3x."""
    fast, slow = _held_pose_run("afntsm", 1), _held_pose_run("afntsm", 5)
    print(f"afntsm MAX: 1 kHz pose {fast * 1e3:.3f} mm, 200 Hz pose {slow * 1e3:.3f} mm")
    assert slow < 3.0 * fast, (fast, slow)


def test_a_jittery_tracker_is_differenced_over_its_own_stamps():
    """A 200 Hz pose arriving 0-3 ms late at random: differenced over the states' times, the
    velocity of a 5 ms pose step was taken over 2-8 ms and the loop diverged (14 mm MAX with 2 ms of
    jitter); over the poses' own stamps afntsm stays within 3x of its MAX with a 1 kHz pose."""
    fast = _held_pose_run("afntsm", 1)
    jittery = _held_pose_run("afntsm", 5, jitter=3)
    unstamped = _held_pose_run("afntsm", 5, jitter=3, stamped=False)
    print(
        f"afntsm MAX: 1 kHz pose {fast * 1e3:.3f} mm, 200 Hz with 0-3 ms jitter {jittery * 1e3:.3f} mm "
        f"(over the states' times: {unstamped * 1e3:.3f} mm)"
    )
    assert jittery < 3.0 * fast, (fast, jittery)
    assert not unstamped < 3.0 * fast  # the check can fail: without the stamps it does
