"""Where a package's own files (config/, worlds/) are, in the source, devel or install space.

A package's modules lie two folders below the package in the source tree (src/PKG/src/PKG),
which the devel space runs from too; the install space puts them under lib/python3, away
from share/PKG, where only rospkg finds the package.
"""
import os


def package_path(package, relative, anchor):
    """The path of ``relative`` (e.g. ``config/record.yaml``) in ``package``.

    ``anchor`` is the ``__file__`` of a module directly in a package's Python folder
    (src/PKG/src/PKG/), which places the source tree; ``package`` may be another of its
    packages (caa_mi_msgs' message definitions). Raises FileNotFoundError naming every
    place looked in.
    """
    here = os.path.dirname(os.path.abspath(anchor))
    candidates = [os.path.normpath(os.path.join(here, "..", "..", "..", package, relative))]
    try:
        import rospkg  # ROS's package finder, not rospy: needed for an install space only
        candidates.append(os.path.join(rospkg.RosPack().get_path(package), relative))
    except Exception:  # rospkg missing or package not on ROS_PACKAGE_PATH
        pass
    for path in candidates:
        if os.path.exists(path):
            return path
    raise FileNotFoundError("cannot find %s of the package %s (looked in %s)"
                            % (relative, package, ", ".join(candidates)))
