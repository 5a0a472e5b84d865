"""QoS of the lockstep loop.

Reliable, so no step is lost; transient-local with a deep history, so a node or the recorder that
matches late (processes start concurrently) still receives step 0, which is published only once.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LOCKSTEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
