"""The timeline of one trial as a PNG: LOA, motion error and the operator's attention.

Drawn with matplotlib's object API on an Agg canvas (no pyplot), so it works without a
display and does not change the backend of a program that imports it.
"""
import math

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from caa_mi.availability import AvailabilityState
from caa_mi.loa import Initiator, Level
from caa_mi_experiment.metrics import AVAILABILITY_TIMEOUT_S, compute_metrics, trial_window
from caa_mi_experiment.trial import WAYPOINT_VISITED
from caa_mi_experiment.trial_bag import AvailabilitySample, DiagnosticsSample, Event, LoaChange

INITIATOR_STYLE = {  # marker, colour, legend label
    Initiator.OPERATOR: ("o", "tab:blue", "operator switch"),
    Initiator.AI: ("^", "tab:red", "AI switch"),
    Initiator.SYSTEM: ("s", "dimgray", "system switch"),
}
STATE_COLOURS = {AvailabilityState.AVAILABLE: ("tab:green", "available"),
                 AvailabilityState.UNAVAILABLE: ("tab:red", "unavailable"),
                 AvailabilityState.UNKNOWN: ("lightgray", "unknown")}
NOISE_COLOUR = "tab:orange"
SECONDARY_COLOUR = "tab:purple"


def _shade_windows(ax, metrics, right):
    for key, colour in (("noise_windows", NOISE_COLOUR), ("secondary_windows", SECONDARY_COLOUR)):
        for a, b in metrics[key]:
            # An open window lasted at least until the end of the plot.
            ax.axvspan(a, right if b is None else b, color=colour, alpha=0.15, lw=0)


def _state_runs(samples, start):
    """(state, [(x, width), ...]) runs of the availability state, each sample held as long
    as the controller holds it (gaps are left blank)."""
    runs = {}
    for i, s in enumerate(samples):
        following = samples[i + 1].t if i + 1 < len(samples) else s.t
        stop = min(following, s.t + AVAILABILITY_TIMEOUT_S)
        if stop > s.t:
            runs.setdefault(s.state, []).append((s.t - start, stop - s.t))
    return runs


def _no_data(ax, what):
    ax.text(0.5, 0.5, "no %s recorded" % what, transform=ax.transAxes, ha="center",
            va="center", color="gray")


def plot_timeline(record, path, metrics=None):
    """Write the timeline of ``record`` (a :class:`caa_mi_experiment.trial_bag.TrialRecord`) to the
    PNG ``path``.

    Three panels share the trial-time axis (s after trial_start): the LOA as a step with
    each switch marked by its initiator; the controller's error and error average; the
    availability yaw and cognitive availability over a strip coloured by the availability
    state. The laser-noise and secondary-task windows are shaded on every panel and
    waypoint visits are marked on the LOA panel. metrics: :func:`compute_metrics` of the
    record, computed when not given (the windows come from it, so plot and numbers agree).
    """
    metrics = metrics if metrics is not None else compute_metrics(record)
    start, end, _, _ = trial_window(record)
    loa = sorted((LoaChange(*c) for c in record.loa), key=lambda c: c.t)
    diagnostics = sorted((DiagnosticsSample(*d) for d in record.diagnostics), key=lambda d: d.t)
    availability = sorted((AvailabilitySample(*a) for a in record.availability),
                          key=lambda a: a.t)
    events = sorted((Event(*e) for e in record.events), key=lambda e: e.t)
    right = max(end - start, 1e-3)

    fig = Figure(figsize=(12, 8), dpi=100)
    FigureCanvasAgg(fig)
    ax_loa, ax_err, ax_att = fig.subplots(3, 1, sharex=True,
                                          gridspec_kw={"height_ratios": [1, 1, 1.2]})
    for ax in (ax_loa, ax_err, ax_att):
        _shade_windows(ax, metrics, right)
        ax.grid(True, alpha=0.3)

    # LOA: the level in force at the start (before the first change: its previous level),
    # then each change, held to the end.
    if loa:
        before = [c for c in loa if c.t <= start]
        xs = [0.0]
        ys = [before[-1].level if before else loa[0].previous]
        for c in loa:
            if start < c.t <= end:
                xs.append(c.t - start)
                ys.append(c.level)
        xs.append(right)
        ys.append(ys[-1])
        ax_loa.step(xs, ys, where="post", color="black", lw=1.5, label="LOA")
        for initiator, (marker, colour, label) in INITIATOR_STYLE.items():
            switches = [c for c in loa if start <= c.t <= end and c.level != c.previous
                        and c.initiator == initiator]
            if switches:
                ax_loa.scatter([c.t - start for c in switches], [c.level for c in switches],
                               marker=marker, color=colour, s=60, zorder=3, label=label)
    else:
        _no_data(ax_loa, "level of autonomy")
    for e in events:
        if e.name == WAYPOINT_VISITED and start <= e.t <= end:
            ax_loa.axvline(e.t - start, color="tab:green", ls=":", lw=1)
            ax_loa.text(e.t - start, 2.35, e.detail, color="tab:green", ha="center",
                        fontsize=8, clip_on=True)
    ax_loa.set_yticks([int(level) for level in Level])
    ax_loa.set_yticklabels([level.name.lower() for level in Level])
    ax_loa.set_ylim(-0.4, 2.6)
    ax_loa.set_ylabel("LOA")
    handles, labels = ax_loa.get_legend_handles_labels()
    handles += [Patch(color=NOISE_COLOUR, alpha=0.3), Patch(color=SECONDARY_COLOUR, alpha=0.3)]
    labels += ["laser noise", "secondary task"]
    ax_loa.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)

    if diagnostics:
        ts = [d.t - start for d in diagnostics]
        ax_err.plot(ts, [d.error for d in diagnostics], color="tab:gray", lw=0.8,
                    label="error")
        ax_err.plot(ts, [d.error_average for d in diagnostics], color="tab:red", lw=1.5,
                    label="error average")
        ax_err.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    else:
        _no_data(ax_err, "controller diagnostics")
    ax_err.set_ylabel("error (m/s)")

    if availability:
        ts = [a.t - start for a in availability]
        ax_att.plot(ts, [a.yaw for a in availability], color="tab:blue", lw=1, label="yaw")
        ax_att.plot(ts, [a.cognitive_availability for a in availability], color="navy",
                    lw=1.5, ls="--", label="cognitive availability")
        # The state as a strip along the bottom, in axes height so it never hides a curve.
        for state, runs in _state_runs(availability, start).items():
            colour, _ = STATE_COLOURS.get(state, ("black", "state %d" % state))
            ax_att.broken_barh(runs, (0.0, 0.08), transform=ax_att.get_xaxis_transform(),
                               color=colour)
        handles, labels = ax_att.get_legend_handles_labels()
        for state, (colour, label) in STATE_COLOURS.items():
            handles.append(Patch(color=colour))
            labels.append(label)
        ax_att.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.0, 1.0),
                      fontsize=8)
        finite = [v for a in availability for v in (a.yaw, a.cognitive_availability)
                  if math.isfinite(v)]
        if finite:
            low, high = min(finite + [0.0]), max(finite + [0.0])
            pad = max(1.0, 0.1 * (high - low))
            # Room below the curves for the state strip.
            ax_att.set_ylim(low - pad - 0.1 * (high - low + 2 * pad), high + pad)
    else:
        _no_data(ax_att, "availability")
    ax_att.set_ylabel("head yaw (deg)")
    ax_att.set_xlabel("trial time (s)")
    # A small margin, so a switch or visit at the very start or end stays visible.
    ax_att.set_xlim(-0.01 * right, 1.01 * right)

    fig.suptitle("participant %s, controller %s, seed %d: %s (%.1f s)"
                 % (record.participant or "?", record.controller or "?", int(record.seed),
                    metrics["outcome"].replace("_", " "), metrics["completion_time_s"]))
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path, format="png")
