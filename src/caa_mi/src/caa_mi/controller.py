"""The tick logic of the MI / CAA-MI level-of-autonomy controller.

A faithful port of the original C++ controller, run at 5 Hz:

* It runs only while the expert planner's goal is ACTIVE; otherwise nothing accumulates
  and the average is kept.
* error = |expert's commanded linear.x - robot's commanded linear.x|, clipped to 0.1.
* The first 16 ticks build the average as sum/16 with no decision (the reported average is
  that accumulator, as in the original); from the 17th tick on,
  average = 0.06 * error + 0.94 * average and the rule base is evaluated with
  error = average, speed = the robot's commanded linear.x, current_loa and availability.
* When the rule base says switch (output > 0) the controller toggles teleop/autonomy, then
  for 10 s makes no decision and accumulates nothing, then restarts the 16-tick average.
  The original slept and blocked its node; here the ticks go on and report the lockout.
* While availability is unknown, a rule base that reads it (CAA-MI) is replaced by the
  fallback rule base (MI) for that tick.
* The AI never switches out of stop, or while the LOA is unknown.
"""
import math
import enum
from dataclasses import dataclass, field
from typing import Optional

from caa_mi.availability import load_calibration
from caa_mi.fuzzy import load_rule_base
from caa_mi.loa import Level, toggled



class ControllerState(enum.IntEnum):
    """What a tick did, numbered as caa_mi_msgs/ControllerDiagnostics's states."""

    IDLE = 0
    WARMUP = 1
    DECIDING = 2
    LOCKOUT = 3
    NO_LOA = 4
    DISABLED = 5

# Tick times are sums of 1/rate steps; a lockout ends within this of its nominal end.
_TIME_EPSILON = 1e-6


@dataclass
class ControllerParameters:
    """The controller's tunables, with the original's values as defaults."""

    rate: float = 5.0            # ticks per second
    error_clip: float = 0.1      # m/s: the error is clipped to this
    warmup_ticks: int = 16       # ticks averaged before the first decision
    ema_alpha: float = 0.06      # weight of the new error in the running average
    lockout_duration: float = 10.0  # s without decisions after an AI switch
    enabled: bool = True         # false: the AI never switches (its average restarts)

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        checks = [("rate", self.rate > 0, "> 0"),
                  ("error_clip", self.error_clip > 0, "> 0"),
                  ("warmup_ticks", int(self.warmup_ticks) == self.warmup_ticks
                   and self.warmup_ticks >= 1, "an integer >= 1"),
                  ("ema_alpha", 0 < self.ema_alpha <= 1, "in (0, 1]"),
                  ("lockout_duration", self.lockout_duration >= 0, ">= 0")]
        for name, ok, rule in checks:
            value = getattr(self, name)
            if not ok or (isinstance(value, float) and not math.isfinite(value)):
                raise ValueError("parameter %s = %r is out of range: it must be %s"
                                 % (name, value, rule))
        return self


@dataclass
class TickInput:
    """What the controller sees at one tick.

    availability: the filtered absolute head yaw in degrees, or None while unknown.
    loa: the current level of autonomy, or None while unknown.
    """

    t: float
    v_expert: float
    v_cmd: float
    goal_active: bool
    loa: Optional[int]
    availability: Optional[float]


@dataclass
class TickResult:
    """What the controller did at one tick; NaN output and rule 0 when not evaluated."""

    t: float
    state: int
    error: float
    error_average: float
    ticks_in_average: int
    rule_base: str = ""
    availability_known: bool = False
    output: float = math.nan
    rule: int = 0
    switch: bool = False
    target_loa: Optional[int] = None
    lockout_remaining: float = 0.0
    inputs: dict = field(default_factory=dict)


class MixedInitiativeController:
    """Decides when the AI switches the level of autonomy; one :meth:`tick` per period.

    rule_base: the :class:`caa_mi.fuzzy.RuleBase` evaluated each tick.
    fallback: the rule base used while availability is unknown; required when
        ``rule_base`` reads availability, and it must not read it itself.
    """

    def __init__(self, rule_base, fallback=None, parameters=None):
        if rule_base.uses_availability and (fallback is None or fallback.uses_availability):
            raise ValueError("rule base %s reads %s: it needs a fallback rule base that does not"
                             % (rule_base.name, "cognitive_availability"))
        self.rule_base = rule_base
        self.fallback = fallback
        self.parameters = (parameters or ControllerParameters()).validate()
        self._sum = 0.0
        self._count = 0
        self.average = 0.0
        self._lockout_end = None
        self.switches = 0

    def _restart_average(self):
        self._sum = 0.0
        self._count = 0
        self.average = 0.0

    def set_parameters(self, parameters):
        """Use ``parameters`` from the next tick on (a lab's dynamic_reconfigure); a new
        lockout_duration applies from the next switch. Raises ValueError when out of range."""
        self.parameters = parameters.validate()

    def tick(self, inp):
        """Advance one tick with ``inp`` (a :class:`TickInput`); return a :class:`TickResult`."""
        p = self.parameters
        error = min(abs(inp.v_expert - inp.v_cmd), p.error_clip)
        availability_known = inp.availability is not None and not math.isnan(inp.availability)

        def result(state, **extra):
            return TickResult(t=inp.t, state=state, error=error, error_average=self.average,
                              ticks_in_average=self._count,
                              availability_known=availability_known, **extra)

        if not p.enabled:
            # Re-enabled, the AI decides on what happens from then on, after a fresh warm-up.
            self._lockout_end = None
            self._restart_average()
            return result(ControllerState.DISABLED)

        if self._lockout_end is not None:
            remaining = self._lockout_end - inp.t
            if remaining > _TIME_EPSILON:
                return result(ControllerState.LOCKOUT, lockout_remaining=remaining)
            self._lockout_end = None
            self._restart_average()

        if not inp.goal_active:
            return result(ControllerState.IDLE)
        if inp.loa not in (Level.TELEOP, Level.AUTONOMY):
            return result(ControllerState.NO_LOA)

        if self._count < p.warmup_ticks:
            self._sum += error
            self._count += 1
            self.average = self._sum / p.warmup_ticks
            return result(ControllerState.WARMUP)

        self.average = p.ema_alpha * error + (1.0 - p.ema_alpha) * self.average
        rule_base = self.rule_base
        if rule_base.uses_availability and not availability_known:
            rule_base = self.fallback
        inputs = {"error": self.average, "speed": inp.v_cmd, "current_loa": float(inp.loa)}
        if availability_known:
            inputs["cognitive_availability"] = inp.availability
        fuzzy = rule_base.evaluate(inputs)
        extra = dict(rule_base=rule_base.name, output=fuzzy.output, rule=fuzzy.rule,
                     switch=fuzzy.switch, inputs=inputs)
        if fuzzy.switch:
            self.switches += 1
            self._lockout_end = inp.t + p.lockout_duration
            extra.update(target_loa=int(toggled(inp.loa)), lockout_remaining=p.lockout_duration)
        return result(ControllerState.DECIDING, **extra)


def build_controller(rule_base, fallback_rule_base, attention_calibration="", parameters=None):
    """The controller a node's parameters describe: its rule base and the fallback (builtin
    names or FLL paths), the calibrated attention thresholds (a calibrate_attention YAML;
    "": the rule base's own) and its :class:`ControllerParameters`.

    Returns (the :class:`MixedInitiativeController`, the thresholds read or None); raises
    caa_mi.fuzzy.RuleBaseError or ValueError saying what is wrong.
    """
    main, fallback = load_rule_base(rule_base), load_rule_base(fallback_rule_base)
    limits = None
    if attention_calibration:
        limits = load_calibration(attention_calibration)
        main.set_availability_thresholds(limits["available_max"], limits["unavailable_min"])
    return MixedInitiativeController(main, fallback, parameters), limits


def diagnostics_fields(inp, result):
    """caa_mi_msgs/ControllerDiagnostics's fields (its stamp aside) for one tick: its
    :class:`TickInput` and :class:`TickResult`; an unknown LOA reads 0, an unknown
    availability NaN."""
    return dict(state=result.state, rule_base=result.rule_base,
                availability_known=result.availability_known, goal_active=inp.goal_active,
                v_expert=inp.v_expert, v_cmd=inp.v_cmd, error=result.error,
                error_average=result.error_average, ticks_in_average=result.ticks_in_average,
                speed=result.inputs.get("speed", inp.v_cmd),
                current_loa=0 if inp.loa is None else int(inp.loa),
                cognitive_availability=math.nan if inp.availability is None
                else inp.availability,
                output=result.output, rule=result.rule, switch_requested=result.switch,
                lockout_remaining=result.lockout_remaining)
