# operator_display: the LOA and robot status as a text marker, and the footprint, for rviz.
rate: 2.0                # Hz: status text and footprint
robot_frame: base_link   # frame of the text marker and the footprint polygon
footprint_length: 0.99   # m along x, as move_base.yaml's footprint_length
footprint_width: 0.67    # m along y, as move_base.yaml's footprint_width
text_height: 0.5         # m, one line of text
text_z: 1.5              # m above robot_frame: the text's anchor (drawn above it)
timeout: 2.0             # s: older odometry or goal status is shown as missing
