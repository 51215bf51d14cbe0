"""tde_description: the URDF files hold their sources' numbers (the paper's Table 1, UR's DH
table and dynamics, Franka's DH table and datasheet limits, Gaz et al.'s identified dynamics and
the friction fit stated in panda.urdf), the table of descriptions agrees with the files, and an
unknown robot is refused by name. No Pinocchio or MuJoCo here: the URDF is read as XML."""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import tde_description
from tde_core.model import ArmModel
from tde_description import DESCRIPTIONS, ROBOTS, urdf_path, urdf_text

REPO_SHARE = "ros2_ws/install/tde_description/share/tde_description/urdf"


def root(robot):
    return ET.fromstring(urdf_text(robot))


def joints(robot):
    """{name: element} of the movable joints."""
    return {j.get("name"): j for j in root(robot).iter("joint") if j.get("type") != "fixed"}


def chain(robot):
    """The movable joints from the root link to the tip, following parent -> child."""
    r = root(robot)
    by_parent = {j.find("parent").get("link"): j for j in r.iter("joint")}
    children = {j.find("child").get("link") for j in r.iter("joint")}
    (link,) = [lk.get("name") for lk in r.iter("link") if lk.get("name") not in children]
    out = []
    while link in by_parent:
        j = by_parent[link]
        if j.get("type") != "fixed":
            out.append(j)
        link = j.find("child").get("link")
    return out


def floats(element, attribute, default="0 0 0"):
    return np.array([float(v) for v in (element.get(attribute) or default).split()])


def inertial(robot, link):
    el = root(robot).find(f"link[@name='{link}']/inertial")
    i = el.find("inertia").attrib
    tensor = np.array(
        [
            [float(i["ixx"]), float(i["ixy"]), float(i["ixz"])],
            [float(i["ixy"]), float(i["iyy"]), float(i["iyz"])],
            [float(i["ixz"]), float(i["iyz"]), float(i["izz"])],
        ]
    )
    origin = el.find("origin")
    assert np.all(floats(origin, "rpy") == 0.0), f"{robot} {link}: the inertia is along the link frame's axes"
    return float(el.find("mass").get("value")), floats(origin, "xyz"), tensor


def child_link(joint):
    return joint.find("child").get("link")


def dynamics(joint):
    d = joint.find("dynamics")
    return float(d.get("damping")), float(d.get("friction"))


def limit(joint):
    lim = joint.find("limit")
    return tuple(float(lim.get(k)) for k in ("lower", "upper", "effort", "velocity"))


def origin(joint):
    o = joint.find("origin")
    return floats(o, "xyz"), floats(o, "rpy")


def test_the_table_covers_the_robots():
    assert tuple(DESCRIPTIONS) == ROBOTS == ("planar2", "planar3", "ur5e", "panda")
    for robot, d in DESCRIPTIONS.items():
        assert d.name == robot
        with pytest.raises(dataclasses.FrozenInstanceError):
            d.home = ()  # frozen


@pytest.mark.parametrize("robot", ROBOTS)
def test_files_are_package_data_and_installed(robot, repo_root):
    path = urdf_path(robot)
    assert path.is_file() and path.name == f"{robot}.urdf"
    # (the source file itself, also through colcon's build folder of symlinks)
    assert path.resolve() == repo_root / "tde_description" / "tde_description" / "urdf" / f"{robot}.urdf"
    assert urdf_text(robot) == path.read_text()
    index = repo_root / "ros2_ws/install/tde_description/share/ament_index/resource_index/packages/tde_description"
    assert index.exists(), "the ament index marks tde_description installed"
    installed = repo_root / REPO_SHARE / f"{robot}.urdf"
    assert installed.is_file(), f"{installed}: `make setup` installs the URDF files to share/tde_description/urdf"
    assert installed.read_text() == urdf_text(robot)


CITATIONS = {
    "planar2": ("doi:10.1155/2017/4275201", "Table 1"),
    "planar3": ("designed for this project", "doi:10.1155/2017/4275201"),
    "ur5e": ("Universal Robots", "DH Parameters", "physical_parameters.yaml", "joint_limits.yaml"),
    "panda": ("Gaz", "doi:10.1109/LRA.2019.2931248", "modified-DH", "datasheet"),
}


@pytest.mark.parametrize("robot", ROBOTS)
def test_each_file_cites_its_sources_at_the_top(robot):
    text = urdf_text(robot)
    head = text[: text.index("<robot")]
    assert "<!--" in head, f"{robot}.urdf has no comment before <robot>"
    for needle in CITATIONS[robot]:
        assert needle in head, f"{robot}.urdf's header does not cite {needle!r}"


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_table_agrees_with_the_file(robot):
    d = DESCRIPTIONS[robot]
    links = {lk.get("name") for lk in root(robot).iter("link")}
    assert d.ee_frame in links
    assert tuple(j.get("name") for j in chain(robot)) == d.joint_names
    assert set(joints(robot)) == set(d.joint_names)
    assert d.n == len(d.home) == len(d.joint_names)
    assert d.task_axes == ((0, 1) if robot.startswith("planar") else (0, 1, 2)) and d.m == len(d.task_axes)
    assert len(d.gravity) == 3 and math.isclose(np.linalg.norm(d.gravity), 9.81)
    down = 1 if robot.startswith("planar") else 2  # the planar arms' plane is vertical, y up
    assert d.gravity[down] == -9.81
    for j, q in zip(chain(robot), d.home):
        lower, upper, _, _ = limit(j)
        assert lower + 0.05 < q < upper - 0.05, f"{robot} home: {j.get('name')} = {q} near its limits"
        assert j.find("axis").get("xyz") == "0 0 1"


@pytest.mark.parametrize("robot", ROBOTS)
def test_unknown_robot_names_the_valid_ones(robot):
    for call in (urdf_path, urdf_text, DESCRIPTIONS.__getitem__, tde_description.description):
        with pytest.raises(ValueError, match="unknown robot 'ur5': valid robots are planar2, planar3, ur5e, panda$"):
            call("ur5")
    assert "ur5" not in DESCRIPTIONS and DESCRIPTIONS.get("ur5") is None
    with pytest.raises(KeyError):  # the mapping protocol holds too
        DESCRIPTIONS["ur5"]


def test_planar2_is_table_1():
    """The paper's arm: Table 1 as tde_core.model.ArmModel holds it."""
    arm = ArmModel()
    j1, j2 = chain("planar2")
    (m1, c1, i1), (me, ce, ie) = inertial("planar2", "link1"), inertial("planar2", "link2")
    assert (m1, me) == (arm.m1, arm.me)
    np.testing.assert_array_equal(c1, [arm.lc1, 0, 0])
    np.testing.assert_array_equal(ce, [arm.lce * math.cos(arm.delta_e), arm.lce * math.sin(arm.delta_e), 0])
    assert (i1[2, 2], ie[2, 2]) == (arm.I1, arm.Ie)
    for tensor in (i1, ie):  # no product of inertia couples the plane to the rest
        assert tensor[0, 2] == tensor[1, 2] == tensor[0, 1] == 0.0
    np.testing.assert_array_equal(origin(j1)[0], [0, 0, 0])
    np.testing.assert_array_equal(origin(j2)[0], [arm.l1, 0, 0])
    ee = root("planar2").find("joint[@name='ee_joint']")
    assert ee.get("type") == "fixed" and child_link(ee) == "ee"
    np.testing.assert_array_equal(origin(ee)[0], [arm.l2, 0, 0])
    assert dynamics(j1) == (arm.Fv1, arm.Fc1) and dynamics(j2) == (arm.Fv2, arm.Fc2)


def test_planar3_links_are_uniform_boxes_and_reach_the_circle():
    lengths = []
    for j in chain("planar3"):
        link = child_link(j)
        box = [v for v in root("planar3").findall(f"link[@name='{link}']/visual") if v.find("geometry/box") is not None]
        (box,) = box
        size = floats(box.find("geometry/box"), "size")
        centre = floats(box.find("origin"), "xyz")
        m, c, tensor = inertial("planar3", link)
        L, w, h = size
        assert m == pytest.approx(400.0 * L * w * h, rel=1e-12)  # 400 kg/m^3, 1 kg per metre
        np.testing.assert_allclose(c, centre, rtol=0, atol=0)
        np.testing.assert_allclose(
            np.diag(tensor), m * np.array([w * w + h * h, L * L + h * h, L * L + w * w]) / 12, rtol=1e-12
        )
        assert dynamics(j) == (10.0, 10.0)
        lengths.append(L)
    # the link lengths are the joints' (and the ee's) offsets along x
    offsets = [origin(j)[0][0] for j in chain("planar3")[1:]]
    offsets.append(origin(root("planar3").find("joint[@name='ee_joint']"))[0][0])
    assert offsets == lengths == [1.0, 0.8, 0.6]
    # reachable: the annulus max(0, 2 max(l) - sum(l)) <= |x| <= sum(l); the paper's circle (eq 45)
    r_min, r_max = max(0.0, 2 * max(lengths) - sum(lengths)), sum(lengths)
    angles = np.linspace(0, 2 * math.pi, 721)
    circle = np.stack([1 + 0.6 * np.cos(angles), 1 + 0.6 * np.sin(angles)], -1)
    r = np.linalg.norm(circle, axis=-1)
    assert r_min < r.min() and r.max() < r_max - 0.3


# Universal Robots' DH table and dynamics for the UR5e (the support article, "DH Parameters for
# calculations of kinematics and dynamics")
UR5E_A = (0.0, -0.425, -0.3922, 0.0, 0.0, 0.0)
UR5E_D = (0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996)
UR5E_ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
UR5E_MASS = (3.761, 8.058, 2.846, 1.37, 1.3, 0.365)
UR5E_COM_DH = (
    (0.0, -0.02561, 0.00193),
    (0.2125, 0.0, 0.11336),
    (0.15, 0.0, 0.0265),
    (0.0, -0.0018, 0.01634),
    (0.0, 0.0018, 0.01634),
    (0.0, 0.0, -0.001159),
)


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_ur5e_is_universal_robots_dh_table():
    js = chain("ur5e")
    outgoing = [origin(j) for j in js[1:]] + [
        origin(root("ur5e").find("joint[@name='wrist_3_link-tool0_fixed_joint']"))
    ]
    for i, (xyz, rpy) in enumerate(outgoing):
        np.testing.assert_array_equal(xyz, [UR5E_A[i], 0, UR5E_D[i]])
        np.testing.assert_allclose(rpy, [UR5E_ALPHA[i], 0, 0], rtol=0, atol=1e-15)
        m, c, tensor = inertial("ur5e", child_link(js[i]))
        assert m == UR5E_MASS[i]
        # this file's link frame i -> DH frame i: Tz(d) Tx(a) Rx(alpha)
        in_dh = rot_x(UR5E_ALPHA[i]).T @ (c - np.array([UR5E_A[i], 0, UR5E_D[i]]))
        np.testing.assert_allclose(in_dh, UR5E_COM_DH[i], rtol=0, atol=1e-15)
        assert np.all(np.linalg.eigvalsh(tensor) > 0)
    assert [limit(j)[2] for j in js] == [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]
    assert all(limit(j)[3] == math.pi for j in js)
    assert [limit(j)[1] for j in js] == [2 * math.pi, 2 * math.pi, math.pi, 2 * math.pi, 2 * math.pi, 2 * math.pi]


# Franka Emika's modified-DH table: (a_{i-1}, d_i, alpha_{i-1}) of joints 1-7 and the flange
PANDA_DH = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
    (0.0, 0.107, 0.0),
)
# Gaz et al. 2019, supplementary Tables VIII and IX (p-hat): m, c, (Ixx, Ixy, Ixz, Iyy, Iyz, Izz)
GAZ = (
    (4.970684, (3.875e-03, 2.081e-03, 0.0), (7.0337e-01, -1.3900e-04, 6.7720e-03, 7.0661e-01, 1.9169e-02, 9.1170e-03)),
    (
        0.646926,
        (-3.141e-03, -2.872e-02, 3.495e-03),
        (7.9620e-03, -3.9250e-03, 1.0254e-02, 2.8110e-02, 7.0400e-04, 2.5995e-02),
    ),
    (
        3.228604,
        (2.7518e-02, 3.9252e-02, -6.6502e-02),
        (3.7242e-02, -4.7610e-03, -1.1396e-02, 3.6155e-02, -1.2805e-02, 1.0830e-02),
    ),
    (
        3.587895,
        (-5.317e-02, 1.04419e-01, 2.7454e-02),
        (2.5853e-02, 7.7960e-03, -1.3320e-03, 1.9552e-02, 8.6410e-03, 2.8323e-02),
    ),
    (
        1.225946,
        (-1.1953e-02, 4.1065e-02, -3.8437e-02),
        (3.5549e-02, -2.1170e-03, -4.0370e-03, 2.9474e-02, 2.2900e-04, 8.6270e-03),
    ),
    (
        1.666555,
        (6.0149e-02, -1.4117e-02, -1.0517e-02),
        (1.9640e-03, 1.0900e-04, -1.1580e-03, 4.3540e-03, 3.4100e-04, 5.4330e-03),
    ),
    (
        7.35522e-01,
        (1.0517e-02, -4.252e-03, 6.1597e-02),
        (1.2516e-02, -4.2800e-04, -1.1960e-03, 1.0027e-02, -7.4100e-04, 4.8150e-03),
    ),
)
# Gaz et al., supplementary Table I: the sigmoid friction's phi1 [N m], phi2 [s/rad], phi3 [rad/s]
GAZ_PHI = (
    (5.4615e-01, 0.87224, 6.4068e-01, 1.2794e00, 8.3904e-01, 3.0301e-01, 5.6489e-01),
    (5.1181e00, 9.0657e00, 1.0136e01, 5.5903e00, 8.3469e00, 1.7133e01, 1.0336e01),
    (3.9533e-02, 2.5882e-02, -4.6070e-02, 3.6194e-02, 2.6226e-02, -2.1047e-02, 3.5526e-03),
)
# Franka Emika's datasheet: position [rad], velocity [rad/s], torque [N m]
PANDA_LIMITS = (
    (-2.8973, 2.8973, 87.0, 2.1750),
    (-1.7628, 1.7628, 87.0, 2.1750),
    (-2.8973, 2.8973, 87.0, 2.1750),
    (-3.0718, -0.0698, 87.0, 2.1750),
    (-2.8973, 2.8973, 12.0, 2.6100),
    (-0.0175, 3.7525, 12.0, 2.6100),
    (-2.8973, 2.8973, 12.0, 2.6100),
)


def test_panda_is_franka_dh_table_with_gaz_dynamics():
    js = chain("panda")
    flange = root("panda").find("joint[@name='panda_joint8']")
    assert child_link(flange) == DESCRIPTIONS["panda"].ee_frame
    for (a, d, alpha), j in zip(PANDA_DH, js + [flange]):
        xyz, rpy = origin(j)
        np.testing.assert_allclose(xyz, [a, -math.sin(alpha) * d, math.cos(alpha) * d], rtol=0, atol=1e-15)
        np.testing.assert_allclose(rpy, [alpha, 0, 0], rtol=0, atol=1e-15)
    for (mass, com, (ixx, ixy, ixz, iyy, iyz, izz)), j, lim in zip(GAZ, js, PANDA_LIMITS):
        m, c, tensor = inertial("panda", child_link(j))
        assert m == mass
        np.testing.assert_array_equal(c, com)
        np.testing.assert_array_equal(tensor, [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        assert np.all(np.linalg.eigvalsh(tensor) > 0)  # barycentric tensors: positive as given
        assert limit(j) == lim


def gaz_friction(dq, phi1, phi2, phi3):
    """Gaz et al.'s joint friction torque at velocity dq (supplementary material, section I)."""
    return phi1 / (1 + np.exp(-phi2 * (dq + phi3))) - phi1 / (1 + np.exp(-phi2 * phi3))


def test_panda_friction_is_the_least_squares_fit_of_gaz_sigmoid():
    """panda.urdf's damping and friction: fv dq + fc sgn(dq) fitted to the odd part of Gaz et
    al.'s sigmoid over 0 < dq <= the velocity limit, as the file's header says (4 digits)."""
    for j, phi1, phi2, phi3, (_, _, _, vmax) in zip(chain("panda"), *GAZ_PHI, PANDA_LIMITS):
        v = np.linspace(0.0, vmax, 20001)[1:]
        odd = (gaz_friction(v, phi1, phi2, phi3) - gaz_friction(-v, phi1, phi2, phi3)) / 2
        (fv, fc), *_ = np.linalg.lstsq(np.stack([v, np.ones_like(v)], 1), odd, rcond=None)
        assert dynamics(j) == (float(f"{fv:.4f}"), float(f"{fc:.4f}")), j.get("name")
        assert 0 < fc < phi1 / 2 and fv > 0
