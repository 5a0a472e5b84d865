# State of one robot control point (RCP), a point on the hand driven by the potential field.
string name
geometry_msgs/Point position     # world frame [m]
geometry_msgs/Vector3 velocity   # world frame [m/s]
