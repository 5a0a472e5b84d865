# Readings of every tactile sensor in one lockstep control step, after the sensor model; header.stamp is the
# step's sim time. One entry per sensor in sensor-id order, in parallel arrays, vectors as consecutive triples
# in the world frame: one nested message per sensor took ~1 ms of every 40 ms control step to build and parse
# with the skinned hand's 31 sensors (README, Lockstep).
std_msgs/Header header
string[] sensor        # sensor link name (a skin: the name of the link it covers)
uint16[] sensor_id     # index of the sensor in the hand description's sensor list
bool[] in_contact      # true when the sensed force exceeds the sensor threshold
float64[] position     # 3 per sensor: estimated contact location [m] (valid when in_contact)
float64[] normal       # 3 per sensor: estimated outward object normal, unit (valid when in_contact)
float64[] force        # 1 per sensor: total sensed normal force [N]
