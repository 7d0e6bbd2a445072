"""A node's tf listener in the lockstep trial: the latest transform of each frame from tf
and tf_static, looked up as tf2's buffer does at time 0 (the latest), in the plane."""
import math

from tf2_msgs.msg import TFMessage

from caa_mi_sim.ros.convert import yaw_of


def compose(a, b):
    """The pose ``b`` (x, y, yaw) given in frame ``a`` expressed in a's parent."""
    c, s = math.cos(a[2]), math.sin(a[2])
    yaw = a[2] + b[2]
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1],
            math.atan2(math.sin(yaw), math.cos(yaw)))


class TransformListener:
    """Subscribes to tf and tf_static on ``bus`` and keeps each frame's latest planar
    transform (x, y, yaw) to its parent."""

    def __init__(self, bus, names):
        self._parents = {}  # child frame -> (parent frame, (x, y, yaw))
        bus.subscribe(names("/tf"), TFMessage, self._on_tf)
        bus.subscribe(names("/tf_static"), TFMessage, self._on_tf)

    def _on_tf(self, msg):
        for t in msg.transforms:
            r = t.transform.translation
            self._parents[t.child_frame_id.lstrip("/")] = (
                t.header.frame_id.lstrip("/"), (r.x, r.y, yaw_of(t.transform.rotation)))

    def lookup(self, target, source):
        """The pose (x, y, yaw) of frame ``source`` in frame ``target``, from the latest
        transforms; LookupError when no chain leads from one to the other."""
        target, frame = target.lstrip("/"), source.lstrip("/")
        pose = (0.0, 0.0, 0.0)
        seen = set()
        while frame != target:
            if frame not in self._parents or frame in seen:
                raise LookupError("no transform from %s to %s" % (source, target))
            seen.add(frame)
            frame, transform = self._parents[frame]
            pose = compose(transform, pose)
        return pose
