"""Static checks a ROS maintainer runs: catkin_lint over every package, and roslaunch-check
over every launch file of launch/ (node types, $(find) packages, includes, rosparam files and
the dependencies of the package that installs the file).

Each package owns its launch files (its launch/); the workspace's launch/ links to them.
They are checked by path, through those links, with the check roslaunch-check runs
(roslaunch.rlutil.check_roslaunch, which then leaves out the dependency check), every branch
of each against the dependencies of the package that owns it, and by package after an
install, where roslaunch-check checks the dependencies too."""
import glob
import json
import os
import shutil
import subprocess
import sys

import pytest

from processes import installed_workspace, own_launch_files

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LAUNCH_FILES = sorted(glob.glob(os.path.join(ROOT, "launch", "*.launch")))
# Each package's own launch files (its launch/, which it installs).
OWN_LAUNCH_FILES = own_launch_files(ROOT)

# roslaunch-check's own check of each file given (the script itself needs a file inside a
# package); prints {file: problems}. A $(find) of a missing package raises ResourceNotFound
# out of the check, rather than returning it.
CHECK_BY_PATH = """
import json, sys
import roslaunch.rlutil
problems = {}
for name in sys.argv[1:]:
    try:
        error = roslaunch.rlutil.check_roslaunch(name)
    except Exception as e:
        error = "%s: %s" % (type(e).__name__, e)
    if error:
        problems[name] = error
print(json.dumps(problems))
"""

# roslaunch-check reads only the branches the default arguments take: this reads every
# <node> and $(find) of each file, whatever its if/unless, and checks that the node exists,
# that the package resolves, and that each package installing the file depends on it.
CHECK_EVERY_BRANCH = """
import json, os, re, sys
import xml.etree.ElementTree as ElementTree
import rospkg, roslib.packages
from catkin_pkg.package import parse_package
rospack = rospkg.RosPack()
packages, files = sys.argv[1].split(","), sys.argv[2:]
exec_depends = {p: {d.name for d in parse_package(rospack.get_path(p)).exec_depends} | {p}
                for p in packages}
find = re.compile(r"\\$\\(find\\s+([A-Za-z0-9_]+)\\s*\\)")
problems = {}
for name in files:
    found, used = [], set()
    for element in ElementTree.parse(name).getroot().iter():
        if element.tag in ("node", "test"):
            pkg, node_type = element.get("pkg"), element.get("type")
            used.add(pkg)
            try:
                if not roslib.packages.find_node(pkg, node_type, rospack=rospack):
                    found.append("no node %s in package %s" % (node_type, pkg))
            except rospkg.ResourceNotFound:
                found.append("node %s/%s: no package %s" % (pkg, node_type, pkg))
        for text in list(element.attrib.values()) + [element.text or ""]:
            for match in find.finditer(text):
                used.add(match.group(1))
                try:
                    rospack.get_path(match.group(1))
                except rospkg.ResourceNotFound:
                    found.append("$(find %s): no such package" % match.group(1))
        # An included file of another package, named by $(find), must exist there.
        include = find.match(element.get("file") or "") if element.tag == "include" else None
        rest = element.get("file", "")[include.end():] if include else ""
        if include and "$(" not in rest:
            try:
                path = rospack.get_path(include.group(1)) + rest
                if not os.path.isfile(path):
                    found.append("include %s: no such file" % element.get("file"))
            except rospkg.ResourceNotFound:
                pass  # said above
    for p in packages:
        for missing in sorted(used - exec_depends[p]):
            found.append("%s/package.xml lacks exec_depend %s" % (p, missing))
    if found:
        problems[name] = found
print(json.dumps(problems))
"""


def _fresh_env(tmp_path):
    """The environment without any sourced ROS workspace; ROS writes its logs under tmp."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("ROS_", "CMAKE_PREFIX", "PYTHONPATH", "LD_LIBRARY", "PKG_CONFIG"))}
    env["ROS_HOME"] = str(tmp_path)
    return env


def _in(setup, command, tmp_path):
    """Run ``command`` (a list) in bash with ``setup`` sourced (a fresh ROS environment)."""
    if shutil.which("rospack") is None:
        pytest.skip("ROS is not installed: run scripts/setup.sh")
    if not os.path.isfile(setup):
        pytest.skip("%s is missing: run scripts/setup.sh" % setup)
    return subprocess.run(["bash", "-c", 'source "$0" && exec "$@"', setup] + command,
                          env=_fresh_env(tmp_path), capture_output=True, text=True,
                          timeout=300)


def _problems(proc):
    """{file: problems} that a CHECK_* snippet printed."""
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _listed(problems):
    return "\n".join("%s: %s" % (os.path.relpath(f, ROOT), "; ".join(p) if isinstance(p, list)
                                  else p) for f, p in problems.items())


def _roslaunch_check_failures(stderr):
    """{file: [problem]} from roslaunch-check's report on a folder: after FAILURE:, a line
    "[FILE]:" and then that file's problems, one a line (the first indented), up to the line
    that says where the results went."""
    problems, current = {}, None
    for line in stderr.split("FAILURE:\n", 1)[-1].splitlines():
        if "wrote test file to" in line:
            break
        if line.startswith("[") and line.endswith("]:"):
            current = problems.setdefault(line[1:-2], [])
        elif line.strip() and current is not None:
            current.append(line.strip())
        elif line.strip():
            problems.setdefault("?", []).append(line.strip())
    return problems


def test_there_are_launch_files():
    assert os.path.join(ROOT, "launch", "trial.launch") in LAUNCH_FILES


def test_catkin_lint_reports_no_error_and_no_warning(tmp_path):
    if shutil.which("catkin_lint") is None:
        pytest.skip("catkin_lint is not installed: apt-get install catkin-lint "
                    "(scripts/setup.sh installs it)")
    # -W1: errors and warnings; --strict: a warning fails too. .catkin_lint says what this
    # layout makes it ignore, and why. --offline: no download of the rosdistro index.
    proc = subprocess.run(["catkin_lint", "-W1", "--strict", "--offline", "--color", "never",
                           "--config", os.path.join(ROOT, ".catkin_lint"),
                           os.path.join(ROOT, "src"), os.path.join(ROOT, "tests")],
                          env=_fresh_env(tmp_path), capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, "catkin_lint reports:\n%s%s" % (proc.stdout, proc.stderr)
    assert "checked 5 packages" in proc.stderr, proc.stderr


def test_roslaunch_check_every_launch_file_by_path(tmp_path):
    proc = _in(os.path.join(ROOT, "devel", "setup.bash"),
               [sys.executable, "-c", CHECK_BY_PATH] + LAUNCH_FILES, tmp_path)
    problems = _problems(proc)
    assert problems == {}, "roslaunch-check (by path) reports:\n" + _listed(problems)


@pytest.mark.parametrize("package", sorted(OWN_LAUNCH_FILES) + ["caa_mi_tests"])
def test_every_node_and_package_of_every_branch_resolves(tmp_path, package):
    if package == "caa_mi_tests":  # the tests' own: they include the packages' by $(find)
        files = sorted(glob.glob(os.path.join(ROOT, "tests", "rostest", "*.test"))
                       + glob.glob(os.path.join(ROOT, "tests", "integration", "*.launch")))
    else:
        files = [os.path.join(ROOT, "src", package, "launch", name)
                 for name in OWN_LAUNCH_FILES[package]]
    proc = _in(os.path.join(ROOT, "devel", "setup.bash"),
               [sys.executable, "-c", CHECK_EVERY_BRANCH, package] + files, tmp_path)
    problems = _problems(proc)
    assert problems == {}, "launch files of %s:\n%s" % (package, _listed(problems))


def test_roslaunch_check_every_launch_file_by_package_after_install(tmp_path):
    setup = installed_workspace(ROOT)
    script = _in(setup, ["rospack", "find", "roslaunch"], tmp_path)
    checker = os.path.join(script.stdout.strip(), "scripts", "roslaunch-check")
    if script.returncode != 0 or not os.path.isfile(checker):
        pytest.skip("no roslaunch-check (python3-roslaunch's scripts/roslaunch-check)")
    failures = {}
    for package in OWN_LAUNCH_FILES:
        where = _in(setup, ["rospack", "find", package], tmp_path)
        folder = os.path.join(where.stdout.strip(), "launch")
        assert where.returncode == 0 and folder.startswith(os.path.join(ROOT, "install")), \
            "rospack find %s: %s%s" % (package, where.stdout, where.stderr)
        assert sorted(os.listdir(folder)) == OWN_LAUNCH_FILES[package]
        # A folder: roslaunch-check checks every *.launch in it, as the package's own.
        proc = _in(setup, [sys.executable, checker, "-o", str(tmp_path / (package + ".xml")),
                           folder], tmp_path)
        if proc.returncode != 0:
            problems = _roslaunch_check_failures(proc.stderr)
            assert problems, "roslaunch-check %s failed:\n%s%s" % (folder, proc.stdout,
                                                                   proc.stderr[-4000:])
            failures.update(problems)
    assert failures == {}, "roslaunch-check (by package) reports:\n" + _listed(failures)
