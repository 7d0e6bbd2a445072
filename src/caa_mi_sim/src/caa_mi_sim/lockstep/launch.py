"""The trial's nodes as trial.launch starts them, read without a master: each node's private
parameters (its config/*.yaml and the launch's overrides, as roslaunch would set them),
its remappings and arguments; and :class:`Node`, what each of the lockstep trial's nodes
has of ROS (its name, parameters, topics, timers and log)."""
import shlex

import genpy

from caa_mi.parameters import build_parameters
from caa_mi_sim.lockstep.bus import Names, Timer

#: The nodes of trial.launch (operator:=simulated record:=true) that the lockstep trial
#: runs, by name: (package, type). Any other node, or a missing one, stops it.
TRIAL_NODES = {
    "map_server": ("caa_mi_sim", "map_server"), "sim_bridge": ("caa_mi_sim", "sim_bridge"),
    "laser_noise": ("caa_mi_sim", "laser_noise"), "move_base": ("caa_mi_sim", "move_base"),
    "expert_move_base": ("caa_mi_sim", "move_base"), "mixer": ("caa_mi", "mixer"),
    "teleop": ("caa_mi", "teleop"), "mi_controller": ("caa_mi", "mi_controller"),
    "simulated_operator": ("caa_mi_sim", "simulated_operator"),
    "availability": ("caa_mi", "availability"),
    "secondary_task": ("caa_mi_experiment", "secondary_task"),
    "trial_director": ("caa_mi_experiment", "trial_director"),
    "trial_recorder": ("caa_mi_experiment", "trial_recorder"),
}
#: The nodes of sim_baseline.launch (operator:=simulated record:=true): the secondary task
#: alone, on a clock without a simulation.
BASELINE_NODES = {
    "sim_clock": ("caa_mi_sim", "sim_clock"),
    "simulated_operator": ("caa_mi_sim", "simulated_operator"),
    "availability": ("caa_mi", "availability"),
    "secondary_task": ("caa_mi_experiment", "secondary_task"),
    "trial_director": ("caa_mi_experiment", "trial_director"),
    "trial_recorder": ("caa_mi_experiment", "trial_recorder"),
}


class TrialLaunch:
    """What the launch file ``path`` with ``arguments`` (name:=value) starts, through
    roslaunch's own loader (it resolves $(find), $(arg), <rosparam> files and <remap>
    as roslaunch does; no master is involved). ValueError when it cannot be loaded, or
    starts other nodes than ``expected`` ({name: (package, type)}: TRIAL_NODES, or
    BASELINE_NODES for sim_baseline.launch)."""

    def __init__(self, path, arguments, expected=None):
        expected = TRIAL_NODES if expected is None else expected
        from rospkg import ResourceNotFound
        from roslaunch.config import ROSLaunchConfig
        from roslaunch.core import RLException
        from roslaunch.xmlloader import XmlLoader
        config = ROSLaunchConfig()
        try:
            XmlLoader().load(path, config, argv=["lockstep"] + list(arguments), verbose=False)
        except (RLException, ResourceNotFound) as error:
            raise ValueError("%s: %s" % (path, error)) from None
        self.path = path
        self.nodes = {n.name: n for n in config.nodes if n.namespace == "/"}
        found = {name: (n.package, n.type) for name, n in self.nodes.items()}
        if found != expected or len(config.nodes) != len(self.nodes):
            extra = sorted(set(found.items()) - set(expected.items()))
            missing = sorted(set(expected.items()) - set(found.items()))
            raise ValueError("%s starts other nodes than the lockstep engine runs (more: %s; "
                             "missing: %s)" % (path, extra or "none", missing or "none"))
        self._params = {}
        for key, param in config.params.items():
            namespace, _, name = key.rpartition("/")
            self._params.setdefault(namespace.lstrip("/"), {})[name] = param.value

    def params(self, node):
        """Node ``node``'s private parameters, {name: value}."""
        return dict(self._params.get(node, {}))

    def remaps(self, node):
        """Node ``node``'s remappings, [(from, to)]."""
        return list(self.nodes[node].remap_args)

    def option(self, node, option):
        """The value of ``--option`` in node ``node``'s command-line arguments, or None."""
        args = shlex.split(self.nodes[node].args or "")
        return args[args.index(option) + 1] if option in args[:-1] else None


class Node:
    """One node of the lockstep trial: ``name``, its private parameters and remappings from
    ``launch``, its topics on ``bus``, its timers (fired by the engine on the clock's ticks)
    and ``log(level, text)``."""

    def __init__(self, name, launch, bus, log):
        self.name = name
        self.bus = bus
        self._params = launch.params(name)
        self.names = Names(name, launch.remaps(name))
        self._log = log
        self.timers = []

    def parameters(self, cls, prefix="", **overrides):
        """``cls`` from the private parameters, as the node's read_parameters builds it;
        ValueError names the node and the parameter."""
        try:
            return build_parameters(cls, self._params.get, prefix, "~", **overrides)
        except ValueError as error:
            raise ValueError("/%s: %s" % (self.name, error)) from None

    def param(self, name, default):
        """The private parameter ``name`` (``default`` when unset), as private_param."""
        return self._params.get(name, default)

    def now(self):
        """The clock as the node reads it (s)."""
        return self.bus.now

    def stamp(self):
        """The clock as a stamp."""
        return genpy.Time.from_sec(self.bus.now)

    def publish(self, name, msg, latch=False):
        """Publish ``msg`` on the node's topic ``name``."""
        self.bus.publish(self.names(name), msg, self.name, latch)

    def subscribe(self, name, msg_class, callback):
        """Subscribe ``callback`` to the node's topic ``name``."""
        self.bus.subscribe(self.names(name), msg_class, callback)

    def timer(self, rate, callback):
        """A timer calling ``callback()`` at ``rate`` Hz of sim time."""
        self.timers.append(Timer("/%s" % self.name, rate, callback, self.bus.tolerance))

    def log(self, level, text, *args):
        """A line of the node's log (rospy's loginfo, logwarn: ``level`` INFO, WARN)."""
        self._log(level, "/%s: %s" % (self.name, text % args if args else text))
