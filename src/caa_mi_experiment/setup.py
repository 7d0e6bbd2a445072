# Used by catkin_python_setup() only; do not run it directly. Every subpackage
# (the ROS layer, navigation, ...) is installed, not only the top one.
import os

from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import find_packages, setup

SOURCE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "src")
setup(**generate_distutils_setup(packages=find_packages(SOURCE), package_dir={"": "src"}))
