"""caa_mi_sim.ros.convert: simulation state and plans into standard messages (no master)."""
import genpy

from caa_mi_sim.ros.convert import path_message


def test_a_path_stamps_every_pose_as_itself_in_its_frame():
    path = path_message([(1.0, 2.0), (3.0, 4.5)], genpy.Time(7, 5), "map")
    assert (path.header.stamp, path.header.frame_id) == (genpy.Time(7, 5), "map")
    assert [(p.pose.position.x, p.pose.position.y) for p in path.poses] == [(1.0, 2.0),
                                                                             (3.0, 4.5)]
    assert all(p.header.frame_id == "map" and p.pose.orientation.w == 1.0 for p in path.poses)
    assert path_message([], genpy.Time(0), "map").poses == []
