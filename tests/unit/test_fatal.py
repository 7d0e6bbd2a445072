"""fatal() ends the node wherever it is called, a callback thread included."""
import subprocess
import sys

import pytest

pytest.importorskip("rospy")

SNIPPET = """
import threading, time
from caa_mi.ros.params import fatal
worker = threading.Thread(target=fatal, args=("the map is bad",))
worker.start()
worker.join()
time.sleep(3)
print("still alive")
"""


@pytest.mark.parametrize("where", ["callback thread", "main thread"])
def test_fatal_ends_the_process_with_status_2(where):
    code = SNIPPET if where == "callback thread" else (
        "from caa_mi.ros.params import fatal\nfatal('the map is bad')\nprint('still alive')")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert "still alive" not in proc.stdout
    assert "the map is bad" in proc.stderr + proc.stdout
