"""CAA-MI's experiment protocol, free of ROS: the trial's schedule and waypoints, the
secondary task and its stimuli, the presenter and TLX form, the console's model, bag
recording, metrics and analysis. The nodes under ``nodes/`` wrap it
(caa_mi_experiment.ros); a simulated and a human trial run the same code."""
