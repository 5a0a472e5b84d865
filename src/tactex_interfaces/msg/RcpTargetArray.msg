# Field output for one control step; header.stamp is the sim time of the states it answers.
std_msgs/Header header
RcpTarget[] targets

uint8 FIELD=0   # drive the RCPs with the velocities below
uint8 HOME=1    # large reconfiguration: move the joints to a start configuration, ignore velocities
uint8 mode
uint32 viewpoint  # HOME: which start configuration (0: the initial one; the controller takes it modulo its count)
