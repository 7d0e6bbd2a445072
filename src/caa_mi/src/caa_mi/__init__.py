"""CAA-MI: Cognitive Availability Aware Mixed-Initiative control of a remote mobile robot.

The modules of this package are the ROS-free core: they never import rospy, so they run and
are tested without a ROS master. The nodes under ``nodes/`` convert messages and call them.
"""
import pkgutil

# The modules that the build generates (NAME.cfg, dynamic_reconfigure's) lie in the devel or
# install space's copy of this package: found there too when this source copy comes first.
__path__ = pkgutil.extend_path(__path__, __name__)
