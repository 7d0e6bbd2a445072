"""Box plots of the paper's metrics, a box per controller beside the paper's figures."""
import os

import numpy as np

from caa_mi_experiment.analysis.rows import BASELINE, CONDITIONS, CONTROLLER_LABELS
from caa_mi_experiment.analysis.stats import (BASELINE_METRICS, METRICS, PAPER, TLX_METRICS,
                                              controller_values, is_complete)


def agg_figure(width, height):
    """A matplotlib Figure of ``width`` x ``height`` inches at 100 dpi on an Agg canvas."""
    # The object API on an Agg canvas: no pyplot, no display, the caller's backend untouched.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def box_plots(rows, out_dir, tlx=None):
    """Write one PNG per metric, ``out_dir/box_<metric>.png``, a box per controller.

    Uses the complete trials of rows (as :func:`summarize`), and with tlx the TLX
    metrics. Each box shows its trials as points; the paper's mean and SD, where the paper
    gives them, are drawn beside it. Returns the paths written.
    """
    included = [r for r in rows if r.get("controller") in CONDITIONS and is_complete(r)]
    sources = [(spec, included) for spec in METRICS.values()]
    if tlx is not None:
        tlx_rows = [dict(r, tlx_frustration=r["frustration"]) for r in tlx]
        sources += [(spec, tlx_rows) for spec in TLX_METRICS.values()]
    paths = []
    for spec, source in sources:
        metric, label, unit, scale = spec.name, spec.label, spec.unit, spec.scale
        data = []
        for controller in CONDITIONS:
            values = controller_values(source, metric, scale, controller)
            if values or (controller != BASELINE) or metric in BASELINE_METRICS:
                data.append((controller, values))
        fig = agg_figure(6, 4.5)
        ax = fig.subplots()
        positions = list(range(1, len(data) + 1))
        filled = [(p, v) for p, (_, v) in zip(positions, data) if v]
        if filled:
            ax.boxplot([v for _, v in filled], positions=[p for p, _ in filled], widths=0.5,
                       showmeans=True, manage_ticks=False)
            # Deterministic jitter, so the same data always gives the same picture.
            rng = np.random.default_rng(0)
            for p, values in filled:
                ax.scatter(p + rng.uniform(-0.12, 0.12, len(values)), values, s=14,
                           color="tab:blue", alpha=0.6, zorder=3)
        else:
            ax.text(0.5, 0.5, "no values", transform=ax.transAxes, ha="center",
                    va="center", color="gray")
        shown_paper = False
        for p, (controller, _) in zip(positions, data):
            if metric in PAPER[controller]:
                mean, sd = PAPER[controller][metric]
                ax.errorbar(p + 0.35, mean, yerr=sd, fmt="D", color="tab:red", capsize=4,
                            label=None if shown_paper else "paper mean (SD)")
                shown_paper = True
        for p, (_, values) in zip(positions, data):
            ax.annotate("n=%d" % len(values), (p, 0), xycoords=("data", "axes fraction"),
                        xytext=(0, 3), textcoords="offset points", ha="center", fontsize=8,
                        color="gray")
        ax.set_xticks(positions)
        ax.set_xticklabels([CONTROLLER_LABELS[c] for c, _ in data])
        ax.set_xlim(0.4, len(data) + 0.8)
        ax.set_ylabel(label + (" (%s)" % unit if unit else ""))
        ax.set_title(label)
        ax.grid(True, axis="y", alpha=0.3)
        if shown_paper:
            ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
        path = os.path.join(out_dir, "box_%s.png" % metric)
        fig.savefig(path, format="png")
        paths.append(path)
    return paths

