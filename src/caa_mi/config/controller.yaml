# mi_controller: the MI / CAA-MI level-of-autonomy controller. Defaults are the original's.
rule_base: caa_mi          # caa_mi, mi, or the path of an FLL file
fallback_rule_base: mi     # evaluated while the operator's availability is unknown
attention_calibration: ""  # YAML from calibrate_attention; "": the rule base's 18 / 22 deg
rate: 5.0                  # Hz, ticks of the controller
error_clip: 0.1            # m/s, |v_expert - v_cmd| is clipped to this
warmup_ticks: 16           # ticks averaged (sum / warmup_ticks) before the first decision
ema_alpha: 0.06            # average = ema_alpha * error + (1 - ema_alpha) * average
lockout_duration: 10.0     # s without decisions or accumulation after an AI switch
enabled: true              # false: the AI never switches (dynamic_reconfigure turns it off and on)
command_timeout: 0.5       # s: a silent cmd_vel / cmd_vel_expert reads as zero
goal_status_timeout: 1.0   # s: a silent expert status means no ACTIVE goal
availability_timeout: 1.0  # s: a silent availability topic means availability unknown
