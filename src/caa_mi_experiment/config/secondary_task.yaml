# secondary_task: the mental-rotation secondary task (are the two figures of a pair the same
# object or mirror images?). Times in s of ROS time (sim time under /use_sim_time).
duration: 60.0                # s of a session started without a duration (~start_session, ~start <= 0)
question_timeout: 10.0        # s to answer; unanswered, the question is missed
inter_question_interval: 1.0  # s of blank screen after an answer or a miss
rotation_step: 45.0           # deg: rotations are drawn from 0, step, 2 step, ... max_rotation
max_rotation: 180.0           # deg, at most 360
figures: 16                   # distinct Shepard-Metzler figures (stimulus ids sm-00 ... sm-15)
seed: -1                      # -1: different questions each run; >= 0: the same sequence every run
session: trial                # name carried by every event (e.g. trial, baseline)
stimuli: ""                    # a stimulus set's folder (rosrun caa_mi_experiment make_stimuli): questions drawn from its answers.csv; "": drawn freely
