"""Reading a YAML file of the user's (a world, a site's waypoints, a population) with one
wording for what went wrong."""
import yaml


def read_yaml_file(path, error=ValueError):
    """The content of the YAML file ``path``; raises ``error`` (an exception class) naming
    the file and whether it could not be read or is not valid YAML."""
    try:
        with open(path, encoding="utf-8") as stream:
            return yaml.safe_load(stream)
    except OSError as problem:
        raise error("%s: cannot read: %s" % (path, problem.strerror)) from None
    except yaml.YAMLError as problem:
        raise error("%s: not valid YAML: %s" % (path, problem)) from None
