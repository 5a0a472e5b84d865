# One simulator contact point between a tactile sensor (link or skin) and the object (ground truth, before the
# sensor model).
string sensor                            # sensor link name (a skin: the name of the link it covers)
uint16 sensor_id                         # index of the sensor in the hand description's sensor list
geometry_msgs/Pose sensor_pose           # sensor link frame in the world frame
geometry_msgs/Point position_on_sensor   # contact point on the sensor surface, world frame [m]
geometry_msgs/Point position_on_object   # contact point on the object surface, world frame [m]
geometry_msgs/Vector3 normal_on_object   # simulator's contact normal, unit, pointing from the object to the sensor
float64 normal_force                     # [N]
