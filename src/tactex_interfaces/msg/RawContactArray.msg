# All sensor-object contact points of one lockstep control step (simulator ground truth, before the sensor
# model); header.stamp is the step's sim time. One entry per contact point in parallel arrays, its vectors as
# consecutive triples (the sensor orientation a quaternion x, y, z, w), all in the world frame: one nested
# message per point made building and parsing this topic ~4 ms of every 40 ms control step with the skinned
# hand's ~26 points (README, Lockstep).
std_msgs/Header header
uint16[] sensor_id             # index of the sensor in the hand description's sensor list
string[] sensor                # its name (a skin: the name of the link it covers)
float64[] sensor_position      # 3 per point: origin of the sensor link frame [m]
float64[] sensor_orientation   # 4 per point: orientation of the sensor link frame (x, y, z, w)
float64[] position_on_sensor   # 3 per point: contact point on the sensor surface [m]
float64[] position_on_object   # 3 per point: contact point on the object surface [m]
float64[] normal_on_object     # 3 per point: simulator's contact normal, unit, from the object to the sensor
float64[] normal_force         # 1 per point [N]
