"""The analysis of a set of trials: the paper's table, its statistics, and parameter sweeps.

Pure (no rospy, no rosbag): it works on trial rows, plain dicts with
:data:`caa_mi_experiment.analysis.rows.TRIAL_COLUMNS` made from
:func:`caa_mi_experiment.metrics.compute_metrics` by
:func:`caa_mi_experiment.analysis.rows.trial_row`, so simulated and human trials are analysed
by the same code. ``analyze`` (:mod:`caa_mi_experiment.analyze_cli`) turns bags into rows and
writes what this package computes. Its modules:

* :mod:`~caa_mi_experiment.analysis.rows`: trial rows, trials.csv, the NASA-TLX and --info
  files, the order of a participant's trials;
* :mod:`~caa_mi_experiment.analysis.stats`: the paper's table and its paired tests;
* :mod:`~caa_mi_experiment.analysis.report`: summary.md and summary.json;
* :mod:`~caa_mi_experiment.analysis.plots`: the box plots;
* :mod:`~caa_mi_experiment.analysis.sweeps`: parameter sweeps.

Conventions:

* Controllers are ``mi``, ``caa_mi`` and ``baseline``. A baseline row is a
  secondary-task-only session: only its secondary_* columns (and participant, order, seed,
  complete, bag) are meaningful, the others are empty.
* Incomplete trials (``complete`` false: the run was interrupted) are left out of every
  statistic and listed in the summary; a timed-out trial ran to its end and counts.
* Means and SDs are over trials; the SD is the sample SD (ddof=1). The paired tests compare
  CAA-MI with MI over the participants who have both (a participant with several trials of
  one controller contributes their mean). Differences are CAA-MI minus MI.
* Secondary-task accuracy is reported in percent, as the paper reports it (the rows hold
  the fraction correct / answers).
* A statistic that is undefined (no values, fewer than 2, all differences zero, zero
  variance) is None with the reason in words beside it, never NaN.
"""
