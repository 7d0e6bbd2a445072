"""caa_mi.diagnostics reports as diagnostic_msgs/DiagnosticArray on /diagnostics."""
import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue


class DiagnosticsPublisher:
    """Publishes one node's reports; ``hardware_id`` names the machine's part."""

    def __init__(self, hardware_id=""):
        self.hardware_id = hardware_id
        self._pub = rospy.Publisher("/diagnostics", DiagnosticArray, queue_size=5)

    def publish(self, reports):
        """Publish ``reports`` (caa_mi.diagnostics.Report) in one array, stamped now."""
        msg = DiagnosticArray()
        msg.header.stamp = rospy.Time.now()
        for r in reports:
            msg.status.append(DiagnosticStatus(
                level=int(r.level), name=r.name, message=r.message,
                hardware_id=self.hardware_id,
                values=[KeyValue(key=k, value=v) for k, v in r.values.items()]))
        self._pub.publish(msg)
