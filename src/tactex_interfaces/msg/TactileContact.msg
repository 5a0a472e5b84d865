# One tactile sensor's reading in one control step, after the sensor model.
string sensor                  # sensor link name (a skin: the name of the link it covers)
uint16 sensor_id               # index of the sensor in the hand description's sensor list
bool in_contact                # true when the sensed force exceeds the sensor threshold
geometry_msgs/Point position   # estimated contact location, world frame [m] (valid when in_contact)
geometry_msgs/Vector3 normal   # estimated outward object normal, unit, world frame (valid when in_contact)
float64 force                  # total sensed normal force [N]
