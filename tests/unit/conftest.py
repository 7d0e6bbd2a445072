"""Unit tests on a Python without ROS (scripts/test_python38.sh): a test module that imports
one of ROS's Python modules at its top is skipped there, with the reason, rather than
failing to collect. Tests that need ROS inside a test call pytest.importorskip."""
import pytest

#: ROS 1's Python modules that test modules import: client libraries and message packages,
#: the workspace's own caa_mi_msgs (built into devel/) among them.
ROS_MODULES = {"actionlib", "actionlib_msgs", "caa_mi_msgs", "diagnostic_msgs", "genpy",
               "geometry_msgs", "move_base_msgs", "nav_msgs", "rosbag", "rosgraph",
               "rosgraph_msgs", "roslib", "rospy", "rostest", "sensor_msgs", "std_msgs",
               "std_srvs", "tf2_msgs", "tf2_ros", "visualization_msgs"}


class _Module(pytest.Module):
    def collect(self):
        try:
            return super().collect()
        except self.CollectError as error:
            missing = getattr(error.__cause__, "name", None) or ""
            if missing.split(".")[0] not in ROS_MODULES:
                raise
            pytest.skip("%s needs ROS's %s, which this Python cannot import (source "
                        "devel/setup.bash; the Python 3.8 lane has no ROS)"
                        % (self.path.name, missing), allow_module_level=True)


def pytest_pycollect_makemodule(module_path, parent):
    """Collect every test module as a :class:`_Module`."""
    return _Module.from_parent(parent, path=module_path)
