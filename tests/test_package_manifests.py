"""Each package.xml declares what its code really imports: a colcon user's rosdep installs from it."""

import ast
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

SOURCES = Path(__file__).resolve().parents[1] / "src"
PACKAGES = ("auv_msgs_py", "auv_guidance", "auv_mpc", "auv_sim")
# Python libraries by their rosdep keys (ROS's rosdep database; "-pip" where only PyPI has them).
ROSDEP_KEYS = {"numpy": "python3-numpy", "yaml": "python3-yaml", "scipy": "python3-scipy",
               "matplotlib": "python3-matplotlib", "osqp": "python3-osqp-pip", "daqp": "python3-daqp-pip",
               "mcap": "python3-mcap-pip", "foxglove": "python3-foxglove-sdk-pip", "pyarrow": "python3-pyarrow",
               "dask": "python3-dask-pip", "websockets": "python3-websockets"}
# Imported only where installed, the code doing without it: cvxpy by `auv-sil bench` for its baseline, which
# says so where it is absent (the bench extra); numba for the fast-path RK4's machine code (auv_msgs_py.core.
# compiled_rk4; pip install brings it), the same bits in Python without it. rosdep's python3-numba key resolves
# on no Ubuntu release that Jazzy is built for, so a package.xml naming it would stop `rosdep install`.
OPTIONAL = {"cvxpy", "numba"}


def imported_packages(package):
    """The top-level names a package's modules (and launch files) import, anywhere in the module."""
    names = set()
    for path in (SOURCES / package).rglob("*.py"):
        if path.name == "setup.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names) - {package} - OPTIONAL


def declared_dependencies(package):
    root = ElementTree.parse(SOURCES / package / "package.xml").getroot()
    return {element.text for tag in ("depend", "exec_depend") for element in root.iter(tag)}


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_declares_exactly_what_the_package_imports(package):
    needed = {ROSDEP_KEYS.get(name, name) for name in imported_packages(package)}
    declared = declared_dependencies(package)
    assert not needed - declared, f"{package}/package.xml misses {sorted(needed - declared)}"
    assert not declared - needed, f"{package}/package.xml declares what it does not import: {sorted(declared - needed)}"
