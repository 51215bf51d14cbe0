"""The packages' graph: every import a package makes is declared in its package.xml, and no
package imports one above it (dependencies only point down: tde_description, then tde_core at the
bottom, the bring-up at the top)."""

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
# bottom to top; a package may depend only on packages listed before it
PACKAGES = (
    "tde_description",
    "tde_core",
    "tde_msgs_bridge",
    "tde_sim_node",
    "tde_controller_node",
    "tde_analysis",
    "tde_viz",
    "tde_bringup",
)
# the rosdep key of each third-party module the packages import
MODULE_KEYS = {
    "numpy": "python3-numpy",
    "numba": "python3-numba",
    "pinocchio": "pinocchio",
    "mujoco": "python3-mujoco-pip",
    "matplotlib": "python3-matplotlib",
    "PIL": "python3-pil",
    "rosbags": "python3-rosbags-pip",
    "mcap": "python3-mcap-pip",
    "zstandard": "python3-zstandard",
    "lz4": "python3-lz4",
    "yaml": "python3-yaml",
    "setuptools": "python3-setuptools",
    "rclpy": "rclpy",
    "launch": "launch",
    "launch_ros": "launch_ros",
    "std_msgs": "std_msgs",
    "sensor_msgs": "sensor_msgs",
    "geometry_msgs": "geometry_msgs",
    "rosgraph_msgs": "rosgraph_msgs",
    "rcl_interfaces": "rcl_interfaces",
    "diagnostic_msgs": "diagnostic_msgs",
    "std_srvs": "std_srvs",
    "builtin_interfaces": "builtin_interfaces",
    "lifecycle_msgs": "lifecycle_msgs",
    "trajectory_msgs": "trajectory_msgs",
    "visualization_msgs": "visualization_msgs",
    "foxglove": "python3-foxglove-sdk-pip",
}


def declared(pkg) -> set:
    root = ET.parse(REPO / pkg / "package.xml").getroot()
    assert root.findtext("name") == pkg
    return {e.text.strip() for e in root if e.tag in ("depend", "exec_depend")}


def _by_name(node) -> list:
    """A project package named by a string: a module path ("tde_sim_node.simulator", imported by
    importlib) or a package ("tde_sim_node", whose executable is started): a dependency too."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        head = node.value.split(".")[0]
        if head in PACKAGES and all(part.isidentifier() for part in node.value.split(".")):
            return [head]
    return []


def imported(pkg) -> dict:
    """{top-level module: first file:line using it}, from every Python file of the package (its
    module and its launch files): imports, and project packages named in strings (not docstrings)."""
    out = {}
    for path in sorted((REPO / pkg).rglob("*.py")):
        if path.name == "setup.py":  # build time: setuptools, which ament_python brings
            continue
        tree = ast.parse(path.read_text(), str(path))
        docstrings = {
            id(n.value) for n in ast.walk(tree) if isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)
        }
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            elif id(node) not in docstrings:
                names = _by_name(node)
            for name in names:
                out.setdefault(name.split(".")[0], f"{path.relative_to(REPO)}:{node.lineno}")
    return out


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_import_is_declared_and_points_down(pkg):
    deps, level = declared(pkg), PACKAGES.index(pkg)
    problems = []
    for module, where in sorted(imported(pkg).items()):
        if module in sys.stdlib_module_names or module == "__future__" or module == pkg:
            continue
        if module in PACKAGES:
            if PACKAGES.index(module) > level:
                problems.append(f"{where}: imports {module}, a package above {pkg}")
            elif module not in deps:
                problems.append(f"{where}: imports {module}, not in {pkg}/package.xml")
            continue
        key = MODULE_KEYS.get(module)
        if key is None:
            problems.append(f"{where}: imports {module}, which has no rosdep key in this test's table")
        elif key not in deps:
            problems.append(f"{where}: imports {module}; {pkg}/package.xml lacks <exec_depend>{key}</exec_depend>")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("pkg", PACKAGES)
def test_declared_packages_point_down(pkg):
    ours = declared(pkg) & set(PACKAGES)
    above = sorted(p for p in ours if PACKAGES.index(p) >= PACKAGES.index(pkg))
    assert not above, f"{pkg} depends on {above}, at or above it"


def test_every_package_is_in_the_workspace_and_the_makefile():
    src = REPO / "ros2_ws" / "src"
    assert sorted(p.name for p in src.iterdir()) == sorted(PACKAGES)
    makefile = (REPO / "Makefile").read_text()
    assert f"PKGS := {' '.join(PACKAGES)}" in makefile


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_declared_dependency_is_used(pkg):
    """A package.xml lists what the package uses, no more: a stale entry would hide the real graph."""
    used = {MODULE_KEYS.get(m, m) for m in imported(pkg)}
    assert not sorted(declared(pkg) - used), f"{pkg}/package.xml declares what it does not import"
