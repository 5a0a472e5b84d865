# Forward kinematics of all RCPs for one control step; header.stamp is the step's sim time.
std_msgs/Header header
RcpState[] rcps
