# Field output for one control step; header.stamp is the sim time of the states it answers.
std_msgs/Header header
RcpTarget[] targets
