"""The lockstep session's loop: builds the session's nodes on one bus and steps them on the
schedule the package's docstring (caa_mi_sim.lockstep) states, until the director ends
the session: a trial (trial.launch) or the secondary-task-only baseline
(sim_baseline.launch)."""
from functools import partial

from caa_mi_sim.lockstep.bus import Bus
from caa_mi_sim.lockstep.protocol import DirectorNode, SecondaryTaskNode
from caa_mi_sim.lockstep.robot import (Bridge, LaserNoiseNode, MapServer, MoveBaseNode,
                                       SimClock)
from caa_mi_sim.lockstep.station import (AvailabilityNode, ControllerNode, MixerNode,
                                         SimulatedOperatorNode, TeleopNode)

#: s of sim time within which the director must have started the trial (every component
#: heard, then its start delay); later, something of the stack is missing.
START_LIMIT = 30.0

#: The nodes of a trial after the map server and the bridge, in the order their timers
#: fire on a tick; then those of a baseline after its clock.
TRIAL_STACK = (("laser_noise", LaserNoiseNode),
               ("move_base", partial(MoveBaseNode, "move_base")),
               ("expert_move_base", partial(MoveBaseNode, "expert_move_base")),
               ("mixer", MixerNode), ("teleop", TeleopNode), ("mi_controller", ControllerNode),
               ("simulated_operator", SimulatedOperatorNode), ("availability", AvailabilityNode),
               ("secondary_task", SecondaryTaskNode), ("trial_director", DirectorNode))
BASELINE_STACK = (("simulated_operator", SimulatedOperatorNode),
                  ("availability", AvailabilityNode), ("secondary_task", SecondaryTaskNode),
                  ("trial_director", DirectorNode))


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
    """The nodes of ``launch`` (a caa_mi_sim.lockstep.launch.TrialLaunch of trial.launch, or
    of sim_baseline.launch with ``baseline``) on one bus that records into ``bag`` (a
    caa_mi_sim.lockstep.bus.Bag, or None), logging through ``log(level, now, text)``.
    Raises ValueError naming the node and parameter a node refuses (as its ROS node would
    end with a FATAL line)."""

    def __init__(self, launch, bag, log, baseline=False):
        self.bus = Bus(bag)
        args = (launch, self.bus, self._logged(log))
        if baseline:
            self.clock = _made("sim_clock", SimClock, *args)
        else:
            _made("map_server", MapServer, *args)
            self.clock = _made("sim_bridge", Bridge, *args)
        # A clock tick may fall short of a timer's due time by float sums of steps, never
        # by half a step.
        self.bus.tolerance = self.clock.tolerance
        try:
            self.nodes = [_made(name, factory, *args)
                          for name, factory in (BASELINE_STACK if baseline else TRIAL_STACK)]
            self.director = self.nodes[-1]
            if not (baseline or self.director.p.timeout > 0):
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
        """Step until the director ends the session; return its outcome. RuntimeError when
        it has not started within START_LIMIT s of sim time."""
        bus, clock, director = self.bus, self.clock, self.director
        while not director.ended:
            ticked = clock.step()
            bus.deliver()
            clock.publish_sensors()
            if ticked:
                for timer in self.timers:
                    timer.fire(bus.now)
            if director.director.start is None and bus.now > START_LIMIT:
                raise RuntimeError("the trial did not start within %.0f s of sim time: "
                                   "nothing heard from %s" % (START_LIMIT, ", ".join(
                                       director.director.missing) or "(all heard)"))
        return director.director.outcome

    def interrupt(self):
        """End a running session as interrupted (its trial_end event recorded)."""
        self.director.shutdown()

    def close(self):
        """Let the simulation go."""
        self.clock.close()
