"""Where the package's own files are (a module of its own: in the devel space the package's
__init__ runs from another directory, its submodules from the source)."""
from caa_mi.paths import package_path


def config_path(name):
    """The path of ``name`` in the package's ``config/`` directory."""
    return package_path("caa_mi_experiment", "config/" + name, __file__)
