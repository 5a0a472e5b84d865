# Variant of config/tactex.yaml for `tactex bench exploration --params-file` (README, Triangulation refinement):
# its one difference is the field's refine_faces, 40 instead of 20, attractive sources at the centres of the 40
# largest faces of each triangulation; the configuration of bench/results/variants/refine-faces-40 (session 25),
# whose baseline is bench/results/exploration.md (session 22; dpf+refine unchanged since, bit for bit).
# Default parameters of the tactex graph, keyed by node name (any namespace). The orchestrator passes this
# file to every node, then a run file with the run's own values (URDF, object, seed, start pose).
/**/orchestrator:
  ros__parameters:
    # The run's object estimate: the true bounding box with seeded noise, the stand-in for a camera. The start
    # posture, the viewpoints and the field's sources all come from it.
    estimate_position_noise: 0.01     # [m], std. dev. per axis
    estimate_orientation_noise: 0.05  # [rad], rotation about a random axis
    estimate_size_noise: 0.1          # relative, per axis
    start_side_clearance: 0.015       # [m] the start posture's palm plane outside the estimated box side
    start_wrist_height: 0.22          # [m] its wrist above the box top: the relaxed fingertips 3 cm above
    goal_resend_period: 5.0           # [s] an unanswered Explore goal is sent again after this long
    goal_answer_timeout: 60.0         # [s] the run fails when no Explore goal is answered by then

/**/sim:
  ros__parameters:
    time_step: 0.02           # physics step [s]
    substeps: 2               # physics steps per 40 ms control step
    solver_iterations: 50     # fewer leave the joint motors unconverged: fingers barely follow commands
    gravity: -9.81
    hand_friction: 0.3
    object_friction: 0.5
    object_collision: auto    # 'auto': the exact convex hull for a convex mesh, else the concave triangle mesh
    collision_faces: 600      # a concave collision mesh is decimated to this many triangles (0: never)
    contact_breaking_threshold: 0.01  # relative to body size (Bullet's default: 0.02; README, Contact threshold)
    contact_surface_tolerance: 0.001  # [m] a contact point this far off the object's surface is Bullet's phantom,
                                      # not reported (README, Physics); 0.0: every point
    contact_erp: 0.08         # share of a penetration undone per step (PyBullet's default); 0.5 keeps the fingers
                              # out of the object at some coverage (README, Physics)
    command_timeout: 2.0      # wall seconds before a missing command is reported
    pipelined: true           # step under command k while the graph computes k+1 (a 40 ms actuation delay;
                              # with the skinned hand no coverage lost, RTF x1.5; README, Lockstep); false: in turn
    world_frame: world

/**/tactile:
  ros__parameters:
    force_threshold: 0.05     # [N]
    position_noise: 0.0005    # [m], std. dev.
    normal_source: sensor     # 'sensor' (estimated from the sensor geometry) or 'true' (ablation)
    point_spacing: 0.002      # the point set keeps readings at least this far apart [m] ...
    point_filter: min_distance  # ... ('voxel': the first reading per voxel of this edge)
    cloud_publish_period: 0.5 # sim seconds between contact_cloud messages
    world_frame: world

/**/field:
  ros__parameters:
    grid_spacing: 0.01
    grid_margin: 0.02
    gain: 6.0e-5
    max_speed: 0.35           # [m/s]; in contact the fingers realise about a fifth of it (README, Speed
                              # limit): receiver dpf+refine 60 s, seeds 1-6, coverage@5mm mean 0.679 at 0.15 m/s
                              # and gain 2e-5, 0.825 at 0.35 and 4e-5, 0.844 at 0.35 and 6e-5 (10 refinement
                              # faces; 0.5 m/s: no gain)
    attractive_charge: 1.0
    repulsive_charge: 0.25    # with the skinned hand, receiver dpf+refine 180 s seeds 1-10 mean 0.893 (0.5: 0.816);
                              # the plain hand's best is 0.5 (bench/variants/plain-hand.yaml)
    isolated_contacts: false  # ExplorationConfig: with the skinned hand they cost the first minute
    refine_faces: 40          # this variant (default 20)
    softening: 0.005
    deletion_radius: 0.015
    explored_radius: 0.010    # receiver dpf+refine 60 s, seeds 1-6, coverage@5mm mean: 0.40 at 0.015,
                              # 0.47 at 0.010, 0.46 at 0.008
    repulsive_spacing: 0.004
    default_strategy: dpf+refine
    feedback_every: 5
    status_every: 5
    markers_every: 25
    max_grid_sources: 200000  # goals whose estimate needs more grid sources are refused
    world_frame: world

/**/vmc:
  ros__parameters:
    limit_margin: 0.02
    velocity_scale: 1.0
    world_frame: world

/**/recorder:
  ros__parameters:
    discovery_period: 0.1
    write_period: 0.05        # wall seconds between two takes of the received messages
