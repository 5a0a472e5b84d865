# Variant of config/tactex.yaml for the plain hand (tip and palm pad sensors only, as in the paper):
# `tactex bench exploration --no-skin --params-file` (README, Status). Its differences are the field's
# repulsive_charge, 0.5 in place of 0.25, the isolated-contact charges, on, the lockstep strictly in turn
# (pipelined: false) and the field's speed limit, gain and refinement faces of that time (0.15 m/s, 2e-5,
# 10): the default before the skinned hand.
# Default parameters of the tactex graph, keyed by node name (any namespace). The orchestrator passes this
# file to every node, then a run file with the run's own values (URDF, object, seed, start pose).
/**/orchestrator:
  ros__parameters:
    # The run's object estimate: the true bounding box with seeded noise, the stand-in for a camera. The start
    # posture, the viewpoints and the field's sources all come from it.
    estimate_position_noise: 0.01     # [m], std. dev. per axis
    estimate_orientation_noise: 0.05  # [rad], rotation about a random axis
    estimate_size_noise: 0.1          # relative, per axis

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
    contact_breaking_threshold: 0.02  # Bullet's default, the value of this variant's runs (README, Contact threshold)
    command_timeout: 2.0      # wall seconds before a missing command is reported
    pipelined: false          # true: step under command k while the graph computes k+1 (RTF x1.8, but a
                              # 40 ms actuation delay that costs the field coverage; README, Lockstep)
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
    gain: 2.0e-5
    max_speed: 0.15           # [m/s]; with grid_spacing 0.01 tuned on the receiver (dpf+refine, seed 1, 60 s):
                              # 0.08 m/s and 0.015 m gave coverage@5mm 0.30, 0.15 m/s and 0.01 m give 0.53
    attractive_charge: 1.0
    repulsive_charge: 0.5
    isolated_contacts: true
    refine_faces: 10          # the default of that time (config/tactex.yaml: 20)
    softening: 0.005
    deletion_radius: 0.015
    explored_radius: 0.010    # receiver dpf+refine 60 s, seeds 1-6, coverage@5mm mean: 0.40 at 0.015,
                              # 0.47 at 0.010, 0.46 at 0.008
    repulsive_spacing: 0.004
    default_strategy: dpf+refine
    feedback_every: 5
    status_every: 5
    markers_every: 25
    world_frame: world

/**/vmc:
  ros__parameters:
    limit_margin: 0.02
    velocity_scale: 1.0
    world_frame: world

/**/recorder:
  ros__parameters:
    discovery_period: 0.1
