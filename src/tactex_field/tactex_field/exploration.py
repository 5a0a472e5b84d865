"""One exploration run: the field, its budget and the per-step update (pure; no ROS)."""

from dataclasses import dataclass

import numpy as np

from tactex_field.potential_field import DynamicPotentialField, ObjectEstimate, grid_sources, tangential

STRATEGIES = ('dpf',)


@dataclass(frozen=True)
class EstimateNoise:
    """Noise the field adds to the initial object estimate (stand-in for a camera's error)."""

    position: float = 0.01      # [m]
    orientation: float = 0.05   # [rad]
    size: float = 0.1           # relative


def validate_goal(budget, strategy, center, orientation, size):
    """Return an error message for a malformed Explore goal, or '' when it is valid."""
    if not np.isfinite(budget) or budget <= 0.0:
        return f'sim_time_budget must be a positive number of seconds, got {budget}'
    if strategy not in STRATEGIES:
        return f"unknown strategy '{strategy}'; available: {', '.join(STRATEGIES)}"
    values = np.concatenate([center, orientation, size])
    if not np.all(np.isfinite(values)):
        return 'the object estimate contains NaN or infinite values'
    if abs(np.linalg.norm(orientation) - 1.0) > 1e-3:
        return f'object_pose_estimate.orientation must be a unit quaternion, has norm {np.linalg.norm(orientation):.4f}'
    if np.any(size <= 0.0) or np.any(size > 2.0):
        return f'object_size_estimate must be in (0, 2] m on every axis, got {size.tolist()}'
    return ''


class Exploration:
    """Runs the dynamic potential field for one goal: sources from a noisy estimate, then step by step."""

    def __init__(self, estimate, budget_ns, seed, config, noise=EstimateNoise()):
        rng = np.random.default_rng(seed)
        self.estimate = estimate.corrupted(rng, noise.position, noise.orientation, noise.size)
        self.field = DynamicPotentialField(grid_sources(self.estimate, config.grid_spacing, config.grid_margin), config)
        self.budget_ns = int(budget_ns)
        self.start_ns = None
        self.steps = 0
        self.contact_readings = 0

    def elapsed_ns(self, stamp_ns):
        """Sim time since the first step of this run."""
        return 0 if self.start_ns is None else stamp_ns - self.start_ns

    def termination(self, stamp_ns):
        """'time_budget', 'no_attractive_sources' or '' (keep exploring) at the step stamped ``stamp_ns``."""
        if self.start_ns is not None and self.elapsed_ns(stamp_ns) >= self.budget_ns:
            return 'time_budget'
        if len(self.field.attractive) == 0:
            return 'no_attractive_sources'
        return ''

    def step(self, stamp_ns, rcp_positions, rcp_in_contact, rcp_normals, contact_positions):
        """Update the field with one step's observations and return the RCP velocity targets (n×3)."""
        if self.start_ns is None:
            self.start_ns = stamp_ns
        self.steps += 1
        self.contact_readings += len(contact_positions)
        self.field.observe(rcp_positions, rcp_in_contact, contact_positions)
        velocities = self.field.velocities(rcp_positions)
        return tangential(velocities, rcp_normals, rcp_in_contact)
