"""CAA-MI's simulation side, free of ROS: world files and maps, the pybullet simulation,
the robot's drive. The nodes under ``nodes/`` wrap it (caa_mi_sim.ros)."""
import pkgutil

# The modules that the build generates (NAME.cfg, dynamic_reconfigure's) lie in the devel or
# install space's copy of this package: found there too when this source copy comes first.
__path__ = pkgutil.extend_path(__path__, __name__)
