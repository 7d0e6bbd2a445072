# availability: head yaw -> the operator's cognitive availability.
rate: 10.0                    # Hz at which availability is published
time_constant: 1.0943598      # s; -(1/30)/ln(0.97): the original's alpha 0.03 at 30 fps
initial_window: 0.8333333     # s of plain mean first (the original's 25 frames at 30 fps)
no_face_timeout: 1.5          # s of frames without a face: UNAVAILABLE (turned away or left)
frame_timeout: 1.0            # s without frames: UNKNOWN (the controller falls back to MI)
yaw_offset: 0.0               # deg, straight ahead (calibrate_attention measures it)
available_max: 18.0           # deg
unavailable_min: 22.0         # deg
unavailable_value: 50.0       # deg fed to the controller while no face is seen
attention_calibration: ""     # YAML from calibrate_attention, overriding the three above
