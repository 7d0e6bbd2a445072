"""Shared pytest set-up: the core is importable from the source tree, built or not."""
import os
import sys
import warnings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for package in ("caa_mi", "caa_mi_sim"):
    sys.path.insert(0, os.path.join(ROOT, "src", package, "src"))

# pyfuzzylite 8 converts 1-element arrays to floats, which numpy 1.25+ deprecates.
warnings.filterwarnings("ignore", category=DeprecationWarning, module="fuzzylite")
