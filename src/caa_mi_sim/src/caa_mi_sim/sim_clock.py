"""The sim_clock's parameters: simulation time without a simulation, for sessions with no
robot (the secondary-task-only baseline). Both engines build it from these: the ROS node
(caa_mi_sim.ros.sim_clock_node) and the lockstep one (caa_mi_sim.lockstep.robot.SimClock)."""
from dataclasses import dataclass

from caa_mi.validation import require_at_least, require_positive


@dataclass
class SimClockParameters:
    """The clock's parameters."""

    rate: float = 30.0              # Hz of /clock in sim time (a trial's, see trial_sim.yaml)
    real_time_factor: float = 1.0   # sim s per wall s; 0: as fast as possible

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        require_positive(self, ("rate",))
        require_at_least(self, ("real_time_factor",), 0, "0 runs as fast as possible")
        return self
