# Used by catkin_python_setup() only; do not run it directly.
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["caa_mi_sim"], package_dir={"": "src"}))
