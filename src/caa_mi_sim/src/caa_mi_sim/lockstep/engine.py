"""The lockstep trial's loop: builds the trial's nodes on one bus and steps them on the
schedule the package's docstring (caa_mi_sim.lockstep) states, until the director ends
the trial."""
from caa_mi_sim.lockstep.bus import Bus
from caa_mi_sim.lockstep.protocol import DirectorNode, SecondaryTaskNode
from caa_mi_sim.lockstep.robot import Bridge, LaserNoiseNode, MapServer, MoveBaseNode
from caa_mi_sim.lockstep.station import (AvailabilityNode, ControllerNode, MixerNode,
                                         SimulatedOperatorNode, TeleopNode)

#: s of sim time within which the director must have started the trial (every component
#: heard, then its start delay); later, something of the stack is missing.
START_LIMIT = 30.0


def _made(name, factory, *args):
    """``factory(*args)``, node ``name``; a ValueError it raises names the node, as the node's
    FATAL line would."""
    try:
        return factory(*args)
    except ValueError as error:
        text = str(error)
        raise ValueError(text if text.startswith("/%s: " % name)
                         else "/%s: %s" % (name, text)) from None


class LockstepTrial:
    """The nodes of ``launch`` (a caa_mi_sim.lockstep.launch.TrialLaunch) on one bus that
    records into ``bag`` (a caa_mi_sim.lockstep.bus.Bag, or None), logging through
    ``log(level, text)``. Raises ValueError naming the node and parameter a node refuses
    (as its ROS node would end with a FATAL line)."""

    def __init__(self, launch, bag, log):
        self.bus = Bus(bag)
        args = (launch, self.bus, self._logged(log))
        self.map_server = _made("map_server", MapServer, *args)
        self.bridge = _made("sim_bridge", Bridge, *args)
        # A clock tick may fall short of a timer's due time by float sums of physics steps,
        # never by half a step.
        self.bus.tolerance = self.bridge.p.physics_timestep / 2
        try:
            self.nodes = [_made("laser_noise", LaserNoiseNode, *args),
                          _made("move_base", MoveBaseNode, "move_base", *args),
                          _made("expert_move_base", MoveBaseNode, "expert_move_base", *args),
                          _made("mixer", MixerNode, *args), _made("teleop", TeleopNode, *args),
                          _made("mi_controller", ControllerNode, *args),
                          _made("simulated_operator", SimulatedOperatorNode, *args),
                          _made("availability", AvailabilityNode, *args),
                          _made("secondary_task", SecondaryTaskNode, *args),
                          _made("trial_director", DirectorNode, *args)]
            self.director = self.nodes[-1]
            if not self.director.p.timeout > 0:
                raise ValueError("/trial_director: parameter ~timeout = %r: a lockstep trial "
                                 "needs one, or a trial that never completes never ends"
                                 % self.director.p.timeout)
        except BaseException:
            self.close()
            raise
        self.timers = [timer for node in self.nodes for timer in node.timers]

    def _logged(self, log):
        return lambda level, text: log(level, self.bus.now, text)

    def run(self):
        """Step until the director ends the trial; return its outcome. RuntimeError when
        the trial has not started within START_LIMIT s of sim time."""
        bus, bridge, director = self.bus, self.bridge, self.director
        while not director.ended:
            ticked = bridge.step()
            bus.deliver()
            bridge.publish_sensors()
            if ticked:
                for timer in self.timers:
                    timer.fire(bus.now)
            if director.director.start is None and bus.now > START_LIMIT:
                raise RuntimeError("the trial did not start within %.0f s of sim time: "
                                   "nothing heard from %s" % (START_LIMIT, ", ".join(
                                       director.director.missing) or "(all heard)"))
        return director.director.outcome

    def interrupt(self):
        """End a running trial as interrupted (its trial_end event recorded)."""
        self.director.shutdown()

    def close(self):
        """Let the simulation go."""
        self.bridge.sim.close()
