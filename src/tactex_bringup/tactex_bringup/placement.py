"""Where a run puts the hand (pure: numpy only): the start posture and the viewpoints around the object
estimate, and that estimate itself, the true bounding box with seeded camera-like noise."""

from dataclasses import dataclass

import numpy as np

from tactex_field.potential_field import ObjectEstimate
from tactex_sim.hand_description import HOME_POSITIONS


@dataclass(frozen=True)
class StartPlacement:
    """Where the start posture puts the wrist against the estimated box (the orchestrator's parameters)."""

    side_clearance: float = 0.015  # palm plane outside the box side it faces [m]
    wrist_height: float = 0.22     # wrist above the box top [m]: the relaxed fingertips hang 3 cm above it


def start_configuration(center, extents, yaw=0.0, placement=StartPlacement()):
    """Start posture: the relaxed hand posture with the wrist above the side of the estimated box.

    At zero wrist angles the fingers point down (−z) and the palm faces +x; the wrist is placed ``placement``
    above the box top and outside the box side the palm faces. ``yaw`` [rad] turns the hand about the
    vertical: the palm then faces (cos yaw, sin yaw) from the side opposite that direction.
    """
    facing = np.array([np.cos(yaw), np.sin(yaw)])
    side = abs(facing[0]) * extents[0] / 2.0 + abs(facing[1]) * extents[1] / 2.0  # the box's support distance
    positions = dict(HOME_POSITIONS)
    positions['arm_x'], positions['arm_y'] = (
        float(v) for v in np.asarray(center[:2]) - (side + placement.side_clearance) * facing)
    positions['arm_z'] = float(center[2] + extents[2] / 2.0 + placement.wrist_height)
    positions['wrist_yaw'] = float(yaw)
    return positions


# The viewpoints in the order a large reconfiguration visits them: the start, the opposite side, then the two
# flanks. The opposite side stays inside the wrist yaw range (±3.1 rad) with the controller's limit margin.
VIEWPOINT_YAWS = (0.0, 3.05, np.pi / 2.0, -np.pi / 2.0)


def viewpoint_parameters(center, extents, count, placement=StartPlacement()):
    """vmc parameters of viewpoints 1 .. count-1 (viewpoint 0 is the start configuration)."""
    if not 1 <= count <= len(VIEWPOINT_YAWS):
        raise ValueError(f'viewpoints must be between 1 and {len(VIEWPOINT_YAWS)}, got {count}')
    names = ['arm_x', 'arm_y', 'arm_z', 'wrist_yaw']
    positions = [start_configuration(center, extents, yaw, placement)[n] for yaw in VIEWPOINT_YAWS[1:count]
                 for n in names]
    return {'viewpoint_joint_names': names if positions else [''], 'viewpoint_joint_positions': positions or [0.0]}


def object_estimate(scene, seed, position_noise, orientation_noise, size_noise):
    """The run's only knowledge of where the object is: its bounding box with seeded, camera-like noise.

    The start posture, the viewpoints and the field's sources all come from this one estimate; the true box
    is not used again (only the metrics see the true mesh).
    """
    center, orientation, extents = scene.bounding_box()
    return ObjectEstimate(np.asarray(center, dtype=float), np.asarray(orientation, dtype=float),
                          np.asarray(extents, dtype=float)).corrupted(np.random.default_rng(seed), position_noise,
                                                                      orientation_noise, size_noise)
