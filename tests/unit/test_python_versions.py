"""The workspace's Python runs on Python 3.8, ROS Noetic's: vermin finds nothing newer in
src/ (libraries, nodes, scripts) or tests/."""
import os
import re
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
#: The oldest Python the workspace supports.
TARGET = "3.8"


def test_nothing_needs_a_python_newer_than_3_8():
    pytest.importorskip("vermin", reason="vermin is not installed: run scripts/setup.sh")
    # vermin has no __main__; its console script calls vermin.main(). --eval-annotations:
    # Python 3.8 evaluates annotations (list[int] fails there); --violations: only what
    # breaks the target, and exit status 1 then.
    result = subprocess.run(
        [sys.executable, "-c", "import sys, vermin; sys.exit(vermin.main())",
         "--target=%s-" % TARGET, "--violations", "--eval-annotations", "--no-tips",
         "-vvv", "src", "tests"],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, "code that needs a Python newer than %s:\n%s%s" % (
        TARGET, result.stdout, result.stderr)
    analyzed = re.search(r"Analyzing (\d+) files", result.stdout)
    assert analyzed and int(analyzed.group(1)) > 100, result.stdout  # it saw the files
