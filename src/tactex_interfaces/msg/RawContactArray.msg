# All sensor-object contact points of one lockstep control step; header.stamp is the step's sim time.
std_msgs/Header header
RawContact[] contacts
