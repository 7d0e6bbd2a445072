"""Where the package's own files are (a module of its own: in the devel space the package's
__init__ runs from another directory, its submodules from the source)."""
import os

PACKAGE_DIR = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def config_path(name):
    """The path of ``name`` in the package's ``config/`` directory."""
    return os.path.join(PACKAGE_DIR, "config", name)
