# Progress of the potential-field exploration (every few control steps, and once when it finishes).
uint8 IDLE=0
uint8 EXPLORING=1
uint8 FINISHED=2

uint8 NONE=0                    # reconfiguration values
uint8 SMALL=1
uint8 LARGE=2

std_msgs/Header header
uint8 state
string strategy
float64 elapsed                 # sim time since the goal started [s]
uint32 contact_readings         # in-contact sensor readings received so far
uint32 attractive_sources
uint32 repulsive_sources
float64 coverage_estimate       # share of the contact hull within coverage_radius of a contact (no ground truth)
uint8 reconfiguration           # the reconfiguration in progress
float64[] small_reconfiguration_times   # elapsed sim time at which each small reconfiguration began [s]
float64[] large_reconfiguration_times   # elapsed sim time at which each large reconfiguration began [s]
