# Readings of every tactile sensor in one lockstep control step; header.stamp is the step's sim time.
std_msgs/Header header
TactileContact[] contacts
