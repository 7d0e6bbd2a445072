"""Every package.xml declares what its Python imports: a ROS package by its name, a Python
library by its rosdep key, a pip-only one in the package.xml's pip comment."""
import ast
import glob
import os
import re
import sys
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


def imports_of(package):
    """Top-level modules the package's library, nodes and scripts import (not the stdlib,
    not itself)."""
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
    return {m for m in modules if m not in sys.stdlib_module_names and m != package}


def declared(package):
    """(dependency names, the text of the package.xml's comments)."""
    path = os.path.join(ROOT, "src", package, "package.xml")
    with open(path, encoding="utf-8") as stream:
        text = stream.read()
    root = ElementTree.fromstring(text)
    names = {e.text.strip() for e in root if e.tag.endswith("depend") and e.text}
    return names, " ".join(re.findall(r"<!--(.*?)-->", text, re.S))


@pytest.mark.parametrize("package", ["caa_mi", "caa_mi_sim"])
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


@pytest.mark.parametrize("package", ["caa_mi", "caa_mi_sim", "caa_mi_msgs", "tests"])
def test_package_format_3(package):
    folder = os.path.join(ROOT, package if package == "tests" else os.path.join("src", package))
    root = ElementTree.parse(os.path.join(folder, "package.xml")).getroot()
    assert root.get("format") == "3"
