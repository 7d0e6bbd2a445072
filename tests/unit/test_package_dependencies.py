"""Every package.xml declares what its Python imports: a ROS package by its name, a Python
library by its rosdep key, a pip-only one in the package.xml's pip comment."""
import ast
import glob
import importlib.util
import os
import re
import sys
import sysconfig
import xml.etree.ElementTree as ElementTree

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ROSDEP_KEYS = {"numpy": "python3-numpy", "yaml": "python3-yaml", "cv2": "python3-opencv",
               "scipy": "python3-scipy", "skimage": "python3-skimage",
               "matplotlib": "python3-matplotlib", "mpl_toolkits": "python3-matplotlib",
               "tqdm": "python3-tqdm",
               "rospkg": "python3-rospkg",
               # rosdep's pip keys (scripts/setup.sh skips them: requirements pin them)
               "torch": "python3-pytorch-pip", "pybullet": "python3-pybullet-pip",
               "pybullet_data": "python3-pybullet-pip"}
# No rosdep key exists for these: the package.xml names them in a comment.
PIP_ONLY = {"fuzzylite", "tflite", "dask", "distributed"}


def is_stdlib(module):
    """Whether the top-level ``module`` is the standard library's: sys.stdlib_module_names
    where there is one (Python 3.10+), else where the module is found (Python 3.8)."""
    names = getattr(sys, "stdlib_module_names", None)
    if names is not None:
        return module in names
    return stdlib_by_location(module)


def stdlib_by_location(module):
    """Whether ``module`` is built in, frozen, or found under the standard library's
    directory and not in a site-packages below it."""
    if module in sys.builtin_module_names:
        return True
    spec = importlib.util.find_spec(module)
    if spec is None or not spec.origin:
        return False
    if spec.origin == "frozen":
        return True
    stdlib = os.path.realpath(sysconfig.get_paths()["stdlib"])
    parts = os.path.relpath(os.path.realpath(spec.origin), stdlib).split(os.sep)
    return parts[0] != os.pardir and not {"site-packages", "dist-packages"} & set(parts)


def imports_of(package):
    """Top-level modules the package's library, nodes and scripts import (not the stdlib,
    not itself)."""
    return {m for m in all_imports_of(package) if not is_stdlib(m) and m != package}


def all_imports_of(package):
    """Top-level modules the package's library, nodes and scripts import."""
    base = os.path.join(ROOT, "src", package)
    files = (glob.glob(os.path.join(base, "src", "**", "*.py"), recursive=True)
             + glob.glob(os.path.join(base, "nodes", "*"))
             + glob.glob(os.path.join(base, "scripts", "*")))
    modules = set()
    for path in files:
        with open(path, encoding="utf-8") as stream:
            tree = ast.parse(stream.read(), path)
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                modules.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                modules.add(node.module.split(".")[0])
    return modules


def declared(package):
    """(dependency names, the text of the package.xml's comments)."""
    path = os.path.join(ROOT, "src", package, "package.xml")
    with open(path, encoding="utf-8") as stream:
        text = stream.read()
    root = ElementTree.fromstring(text)
    names = {e.text.strip() for e in root if e.tag.endswith("depend") and e.text}
    return names, " ".join(re.findall(r"<!--(.*?)-->", text, re.S))


@pytest.mark.parametrize("package", ["caa_mi", "caa_mi_experiment", "caa_mi_sim"])
def test_every_import_is_declared(package):
    names, comments = declared(package)
    missing = []
    for module in sorted(imports_of(package)):
        if module in PIP_ONLY:
            if not re.search(r"\b%s\b" % module, comments):
                missing.append("%s (pip: name it in the pip comment)" % module)
        elif ROSDEP_KEYS.get(module, module) not in names:
            missing.append(ROSDEP_KEYS.get(module, module))
    assert missing == [], "%s/package.xml lacks: %s" % (package, ", ".join(missing))


def test_the_check_sees_imports():
    assert {"rospy", "numpy", "fuzzylite"} <= imports_of("caa_mi")
    assert {"pybullet", "actionlib", "scipy"} <= imports_of("caa_mi_sim")
    assert {"rospy", "scipy", "matplotlib"} <= imports_of("caa_mi_experiment")


def test_the_experiment_needs_nothing_of_the_simulation():
    """A lab's human trial runs the protocol on its robot, without pybullet or the
    simulator: caa_mi_experiment neither imports nor declares caa_mi_sim."""
    names, _ = declared("caa_mi_experiment")
    assert "caa_mi_sim" not in names
    assert {"caa_mi_sim", "pybullet", "pybullet_data"} & all_imports_of("caa_mi_experiment") \
        == set()
    launch_files = glob.glob(os.path.join(ROOT, "src", "caa_mi_experiment", "launch", "*"))
    assert {"protocol.launch", "human_trial.launch", "baseline.launch"} <= \
        {os.path.basename(f) for f in launch_files}
    for path in launch_files:  # every element and attribute (the comments may point there)
        for element in ElementTree.parse(path).getroot().iter():
            values = list(element.attrib.values()) + [element.text or ""]
            assert not [v for v in values if "caa_mi_sim" in v], (path, element.attrib)


@pytest.mark.parametrize("package", ["caa_mi", "caa_mi_experiment", "caa_mi_sim", "caa_mi_msgs",
                                     "tests"])
def test_package_format_3(package):
    folder = os.path.join(ROOT, package if package == "tests" else os.path.join("src", package))
    root = ElementTree.parse(os.path.join(folder, "package.xml")).getroot()
    assert root.get("format") == "3"


@pytest.mark.skipif(not hasattr(sys, "stdlib_module_names"),
                    reason="no sys.stdlib_module_names (Python < 3.10) to check against")
def test_the_stdlib_by_location_agrees_with_sys_stdlib_module_names():
    # Where the list is missing (Python 3.8) the check goes by location: both must agree on
    # every module the packages import.
    stdlib = sys.stdlib_module_names  # novm (Python 3.10+: the test skips without it)
    modules = set()
    for package in ("caa_mi", "caa_mi_experiment", "caa_mi_sim"):
        modules |= all_imports_of(package)
    assert {m for m in modules if m in stdlib} >= {"os", "math", "json"}
    assert [m for m in sorted(modules) if stdlib_by_location(m) != (m in stdlib)] == []
