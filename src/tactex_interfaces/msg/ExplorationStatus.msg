# Progress of the potential-field exploration, published once per control step.
uint8 IDLE=0
uint8 EXPLORING=1
uint8 FINISHED=2

std_msgs/Header header
uint8 state
float64 elapsed                 # sim time since the goal started [s]
uint32 contact_readings         # in-contact sensor readings received so far
uint32 attractive_sources
uint32 repulsive_sources
uint32 small_reconfigurations
uint32 large_reconfigurations
