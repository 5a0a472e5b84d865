"""One exploration run: strategy, field, reconfiguration, refinement and budget, step by step (pure; no ROS).

Strategies:
- ``dpf``: the dynamic potential field of the paper's section 3 with its reconfiguration observer.
- ``dpf+refine``: ``dpf`` plus the paper's improvements: attractive sources at the centres of the largest
  faces of a periodic triangulation, and cubically arranged attractive charges around every isolated contact
  (the corners in front of the touched surface; off by default, ``isolated_contacts``); and, beyond the paper,
  large reconfigurations that move the hand on to the next viewpoint around the object, also when the
  exploration stalls (``viewpoints``),
  a grid that grows where contacts show the object reaches beyond its estimated box (``grid_growth``), and
  optionally sources just beyond the open edges of the triangulated surface (``frontier_sources``).
- ``random``: the baseline: all RCPs head for one random target in the exploration space at a time (same
  hand, controller, speed limit and budget); a new target when an RCP reaches it, touches the object, or
  after a timeout.
Each improvement can be switched off alone (``ExplorationConfig``) for ablation.
"""

from dataclasses import dataclass, replace

import numpy as np

from tactex_common.bounds import MAX_COORDINATE, UNIT_TOLERANCE
from tactex_field.potential_field import DynamicPotentialField, SourceGrid, min_squared_distance, tangential
from tactex_field.reconfiguration import LARGE, NONE, SMALL, ReconfigurationConfig, ReconfigurationObserver
from tactex_field.refinement import (coverage_estimate, cube_corners, frontier_points, hull_triangles,
                                     largest_face_centres, surface_triangles)

STRATEGIES = ('dpf', 'dpf+refine', 'random')
# The ways an exploration ends by itself (Exploration.termination); any other end is a failure or a cancel.
TERMINATIONS = ('time_budget', 'no_attractive_sources', 'coverage_target')
# The longest budget a goal may ask for [s], 11.6 days; beyond it a finite value still overflows the nanosecond clock.
MAX_SIM_TIME_BUDGET = 1e6


@dataclass(frozen=True)
class ExplorationConfig:
    """Switches and tunables of the strategies (times in s of sim time, lengths in m)."""

    reconfiguration: bool = True       # dpf, dpf+refine
    refinement: bool = True            # dpf+refine
    # dpf+refine; off by default: with the skinned hand the charges draw the fingers back to touched places and
    # cost the first minute (receiver, seeds 1-4, coverage@5mm at 60 s 0.721 / 0.672 / 0.566 / 0.628 with them,
    # 0.772 / 0.753 / 0.643 / 0.680 without; at 180 s equal)
    isolated_contacts: bool = False
    viewpoints: bool = True            # dpf+refine: large reconfigurations change the viewpoint
    # Coarse to fine: each viewpoint change scales the explored and deletion radii by this (not below the
    # repulsive spacing), so sources left between earlier sweeps survive and the sweeps close up (receiver,
    # 180 s, seeds 1-3, coverage@5mm: 0.615 / 0.594 / 0.535 at 1.0, 0.618 / 0.612 / 0.572 at 0.7,
    # 0.620 / 0.632 / 0.543 at 0.5).
    viewpoint_radius_scale: float = 0.7
    # Beyond the paper: the grid grows a slab of growth_step on each face of its box that a contact comes within
    # growth_band of (the object reaches beyond the estimate there), each face at most growth_limit.
    grid_growth: bool = True           # dpf+refine
    growth_band: float = 0.01
    growth_step: float = 0.02
    growth_limit: float = 0.06
    refine_period: float = 2.0
    # The paper's 10 faces suited the former 0.15 m/s; at 0.35 m/s the sweeps leave more gaps (receiver, 180 s,
    # coverage@5mm / density CV: seeds 1-3 10 faces 0.914 / 0.930 / 0.922, CV 0.193 / 0.261 / 0.270; seeds
    # 1-6 20 faces mean 0.947, CV 0.166-0.199; README, Triangulation refinement).
    refine_faces: int = 20
    # Beyond the paper, off by default: each ball-pivoting triangulation also adds sources this far beyond the
    # open edges of the explored surface (its frontier), where the surface would continue (count per
    # triangulation). 10 sources at 8 mm: more contacts on every run, but coverage@5mm at 180 s (seeds 1-3)
    # receiver 0.706 / 0.834 / 0.532, cylinder 0.747 / 0.723 / 0.574 vs 0.753 / 0.782 / 0.647 and 0.887 /
    # 0.802 / 0.739 without (README, Frontier sources).
    frontier_sources: int = 0
    frontier_step: float = 0.008
    # A face centre within this of an attractive source is not added (0: the paper's rule: every triangulation
    # adds its largest faces' centres anew, so a gap the fingers have not reached gathers one source more per
    # period, 18 at one spot of a 90 s receiver run, and pulls harder). Receiver, 60 s, seeds 1-6, coverage@5mm
    # mean: 0.864 at 0, 0.758 at 5 mm, 0.753 at 10 mm (README, Triangulation refinement).
    refine_spacing: float = 0.0
    # The paper's triangulation of the point set: 'ball_pivoting' (the surface) or 'hull' (refinement module).
    # Receiver, 180 s, seeds 1-3, coverage@5mm: hull 0.618 / 0.612 / 0.572; ball pivoting with the field's radii
    # 0.636 / 0.666 / 0.557, with the refined radii below 0.703 / 0.755 / 0.599 (20 faces: 0.664 / 0.739 / 0.463).
    refine_method: str = 'ball_pivoting'
    pivot_radii: tuple = (0.006, 0.012)  # ball_pivoting: ball radii [m]
    # A refinement source sits on the surface between two sweeps, 5-10 mm from the contacts of both, where the
    # field's radii (10 mm explored, 15 mm free) delete it before a fingertip gets there. It is deleted only by a
    # contact this close (0: the field's explored radius) ...
    refined_radius: float = 0.005
    # ... or an RCP passing without contact this close (0: the field's deletion radius). 5 mm: sources no
    # fingertip can reach hold the hand (0.714 / 0.680 / 0.521); 15 mm: 0.580 / 0.629 / 0.500. The field's radii
    # for the first 30 s (60 s), then these: 0.716 / 0.707 / 0.517 (0.671 / 0.675 / 0.469).
    refined_free_radius: float = 0.008
    isolation_radius: float = 0.02     # a contact with no other contact this close is isolated
    isolation_half_edge: float = 0.012  # half-edge of the cube of charges around it
    coverage_radius: float = 0.01      # hull points this close to a contact count as explored (estimate)
    coverage_target: float = 0.0       # end when the coverage estimate reaches this (0: never)
    random_target_timeout: float = 2.0
    random_reach_radius: float = 0.015


def validate_goal(budget, strategy, center, orientation, size):
    """Return an error message for a malformed Explore goal, or '' when it is valid."""
    if not (np.isfinite(budget) and 0.0 < budget <= MAX_SIM_TIME_BUDGET):
        return f'sim_time_budget must be a number of seconds in (0, {MAX_SIM_TIME_BUDGET:g}], got {budget}'
    if strategy not in STRATEGIES:
        return f"unknown strategy '{strategy}'; available: {', '.join(STRATEGIES)}"
    values = np.concatenate([center, orientation, size])
    if not np.all(np.isfinite(values)):
        return 'the object estimate contains NaN or infinite values'
    if np.any(np.abs(center) > MAX_COORDINATE):
        return (f'object_pose_estimate.position must lie within {MAX_COORDINATE:g} m of the origin, '
                f'got {center.tolist()}')
    if abs(np.linalg.norm(orientation) - 1.0) > UNIT_TOLERANCE:
        return f'object_pose_estimate.orientation must be a unit quaternion, has norm {np.linalg.norm(orientation):.4f}'
    if np.any(size <= 0.0) or np.any(size > 2.0):
        return f'object_size_estimate must be in (0, 2] m on every axis, got {size.tolist()}'
    return ''


class Exploration:
    """Runs one goal: sources from the goal's object estimate, then one ``step`` per control step."""

    def __init__(self, estimate, budget_ns, seed, strategy, field_config, config=ExplorationConfig(),
                 reconfiguration=ReconfigurationConfig()):
        self._rng = np.random.default_rng(seed)
        self.strategy = strategy
        self.config = config
        self.estimate = estimate
        self._grid = SourceGrid(self.estimate, field_config.grid_spacing, field_config.grid_margin)
        self.field = DynamicPotentialField(self._grid.points, field_config)
        self._grow = strategy == 'dpf+refine' and config.grid_growth
        self._refine = strategy == 'dpf+refine' and config.refinement
        self._isolated = strategy == 'dpf+refine' and config.isolated_contacts
        self.observer = ReconfigurationObserver(reconfiguration, strategy == 'dpf+refine' and config.viewpoints)
        self._use_observer = config.reconfiguration and strategy != 'random'
        self.budget_ns = int(budget_ns)
        self.start_ns = None
        self.steps = 0
        self.contact_readings = 0
        self.coverage = 0.0
        self._progress = 0
        self._inserted = 0
        self._viewpoint = 0
        self._next_refine = config.refine_period
        self._target = None
        self._target_since = 0.0

    def elapsed_ns(self, stamp_ns):
        """Sim time since the first step of this run."""
        return 0 if self.start_ns is None else stamp_ns - self.start_ns

    def termination(self, stamp_ns):
        """One of TERMINATIONS, or '' (keep exploring)."""
        if self.start_ns is not None and self.elapsed_ns(stamp_ns) >= self.budget_ns:
            return 'time_budget'
        if len(self.field.attractive) == 0:
            return 'no_attractive_sources'
        if 0.0 < self.config.coverage_target <= self.coverage:
            return 'coverage_target'
        return ''

    def step(self, stamp_ns, rcp_positions, rcp_speeds, tcp_speed, rcp_in_contact, rcp_normals, contact_positions,
             contact_normals):
        """Update with one step's observations; return (RCP velocity targets n×3, viewpoint).

        ``viewpoint`` is None while the field drives the RCPs, else the index of the start configuration the
        joints move to in a large reconfiguration (0: the initial one; the controller wraps it around).

        ``contact_positions`` and ``contact_normals`` (outward estimates) are every in-contact reading of the step.
        """
        if self.start_ns is None:
            self.start_ns = stamp_ns
        t = self.elapsed_ns(stamp_ns) / 1e9
        self.steps += 1
        self.contact_readings += len(contact_positions)
        deleted, inserted = self.field.observe(rcp_positions, rcp_in_contact, contact_positions, contact_normals)
        self._progress += deleted + len(inserted)
        self._inserted += len(inserted)
        if self._grow and inserted:
            self._grow_grid(np.asarray(contact_positions)[inserted])
        if self._isolated:
            for index in inserted:
                self._charge_isolated(np.asarray(contact_positions[index]), np.asarray(contact_normals[index]))
        if t >= self._next_refine:
            self._next_refine += self.config.refine_period
            self.coverage = coverage_estimate(self.field.repulsive, self.config.coverage_radius, self._rng)
            if self._refine:
                triangles = self._triangulation()
                targets = [largest_face_centres(triangles, self.config.refine_faces)]
                if self.config.frontier_sources and self.config.refine_method == 'ball_pivoting':
                    targets.append(frontier_points(triangles, self.config.frontier_step, self.config.frontier_sources,
                                                   self.field.repulsive,
                                                   self.config.refined_radius or self.field.config.explored_radius))
                targets = np.vstack(targets)
                if self.config.refine_spacing > 0 and len(targets) and len(self.field.attractive):
                    targets = targets[min_squared_distance(targets, self.field.attractive)
                                      >= self.config.refine_spacing ** 2]
                self.field.add_attractive(targets,
                                          deletion_radius=self.config.refined_free_radius or None,
                                          explored_radius=self.config.refined_radius or None)
        if self.strategy == 'random':
            return tangential(self._random_velocities(t, rcp_positions, rcp_in_contact), rcp_normals,
                              rcp_in_contact), None
        mode = NONE
        if self._use_observer:
            mode = self.observer.update(t, tcp_speed, float(np.mean(rcp_speeds)), float(np.max(rcp_speeds)),
                                        self._progress, self._inserted)
        if self.observer.viewpoint != self._viewpoint:
            self._viewpoint = self.observer.viewpoint
            self._narrow_radii()
        if mode == LARGE:
            return np.zeros_like(np.asarray(rcp_positions, dtype=float)), self.observer.target
        velocities = self.field.velocities(rcp_positions, invert_attractive=mode == SMALL)
        return tangential(velocities, rcp_normals, rcp_in_contact), None

    def _triangulation(self):
        """The refinement's triangulation of the repulsive sources (``refine_method``)."""
        if self.config.refine_method == 'ball_pivoting':
            return surface_triangles(self.field.repulsive, self.field.repulsive_normals, self.config.pivot_radii)
        return hull_triangles(self.field.repulsive)

    def _narrow_radii(self):
        """Scale the explored and deletion radii by ``viewpoint_radius_scale``, not below the spacing of the
        repulsive sources (the resolution the contact set is kept at); a radius already below it stays."""
        c, scale = self.field.config, self.config.viewpoint_radius_scale

        def narrowed(radius):
            return max(radius * scale, min(radius, c.repulsive_spacing))
        self.field.config = replace(c, explored_radius=narrowed(c.explored_radius),
                                    deletion_radius=narrowed(c.deletion_radius))

    def _grow_grid(self, contacts):
        """Extend the grid where new contacts come close to its box; new points within the explored radius of a
        contact are known surface already and are left out."""
        c = self.config
        points = self._grid.grow(contacts, c.growth_band, c.growth_step, c.growth_limit)
        if len(points):
            far = min_squared_distance(points, self.field.repulsive) >= self.field.config.explored_radius ** 2
            self.field.add_attractive(points[far])

    def _charge_isolated(self, contact, normal):
        """Attractive charges at the corners of a cube around a new contact that has no other contact nearby.

        Corners behind the touched surface (against the estimated outward normal) lie inside the object, where
        they would only pin the finger to the surface; they are left out.
        """
        distances = np.linalg.norm(self.field.repulsive - contact, axis=1)
        if np.sum(distances < self.config.isolation_radius) > 1:  # another contact besides itself
            return
        corners = cube_corners(contact, self.config.isolation_half_edge)
        self.field.add_attractive(corners[(corners - contact) @ normal >= 0.0])

    def _random_velocities(self, t, rcp_positions, rcp_in_contact):
        positions = np.asarray(rcp_positions, dtype=float)
        reached = self._target is not None and (
            np.any(np.linalg.norm(positions - self._target, axis=1) < self.config.random_reach_radius)
            or np.any(rcp_in_contact) or t - self._target_since >= self.config.random_target_timeout)
        if self._target is None or reached:
            self._target = self._grid.points[self._rng.integers(len(self._grid.points))]
            self._target_since = t
        heading = self._target - positions  # straight for the target at the speed limit
        distance = np.maximum(np.linalg.norm(heading, axis=1, keepdims=True), 1e-9)
        return self.field.config.max_speed * heading / distance
