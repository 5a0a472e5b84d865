# Velocity the potential field asks of one robot control point.
string name
geometry_msgs/Vector3 velocity   # world frame [m/s]
