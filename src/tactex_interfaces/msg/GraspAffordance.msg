# One symbolic parallel grasp: a pair of opposing planar faces of the oriented contact point set.
# Face a takes the thumb, face b the opposing fingers. In the frame of the response's header, metres.
uint32 face_a                          # index of face a in the planner's face list of this request
uint32 face_b                          # index of face b
geometry_msgs/Vector3 normal_a         # outward unit normal of face a's fitted plane
geometry_msgs/Vector3 normal_b         # outward unit normal of face b's fitted plane
geometry_msgs/Point centre_a           # centroid of face a's member points
geometry_msgs/Point centre_b           # centroid of face b's member points
float64 area_a                         # area of face a's boundary polygon [m^2]
float64 area_b                         # area of face b's boundary polygon [m^2]
geometry_msgs/Point[] boundary_a       # boundary polygon of face a, in its plane
geometry_msgs/Point[] boundary_b       # boundary polygon of face b, in its plane
float64 parallelism                    # filter outputs, in pipeline order (each > 0: accepted)
float64 face_size
float64 mutual_visibility
float64 face_distance
float64 approach_filter                # optional fifth filter (grasp axis against the approach hint); 0: off
float64 score                          # sum of the filter outputs
float64 centre_term                    # ranking term beyond the paper: grasp centre near the point set's centre;
                                       # affordances are ranked by score + centre_term
float64 width                          # distance between the faces along the grasp axis [m]
float64 overlap_area                   # area of the faces' overlap in the grasping plane [m^2]
geometry_msgs/Point grasp_point_a      # centre of the overlap region projected onto face a (thumb target)
geometry_msgs/Point grasp_point_b      # centre of the overlap region projected onto face b (finger target)
geometry_msgs/Vector3 approach         # unit direction in which the hand approaches the grasp
