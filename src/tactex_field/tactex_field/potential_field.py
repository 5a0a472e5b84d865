"""Dynamic potential field for tactile exploration (Bierbaum et al., sections 2-3). Pure numpy.

The potential is a superposition of harmonic (1/r) sources::

    Phi(x) = sum_a -q_a / r_a  +  sum_r q_r / r_r,      r = sqrt(|x - s|^2 + eps^2)

Attractive sources (charge q_a) start on a uniform grid over the exploration space around the rough
object estimate; repulsive sources (q_r) mark touched surface. Each robot control point (RCP) moves
with v = -k_v grad Phi, limited to a maximum speed. The softening eps keeps the field finite at a source.
Update rules: an attractive source that an RCP passes within ``deletion_radius`` of without contact is
deleted (that space is free); one within ``explored_radius`` of a contact is deleted too (that surface is
known); each contact inserts a repulsive source unless one lies within ``repulsive_spacing``. A source may
be added with radii of its own for either rule (a source put on the surface, in a gap between explored
strips, must survive until a contact comes that close).
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation


@dataclass(frozen=True)
class FieldConfig:
    """Tunables of the field; lengths in metres, speeds in m/s."""

    grid_spacing: float = 0.01
    grid_margin: float = 0.02           # the grid covers the estimated box grown by this on every side
    gain: float = 6e-5                  # k_v [m^3/s per unit charge]
    max_speed: float = 0.35             # tuned with the skinned hand (config/tactex.yaml)
    attractive_charge: float = 1.0
    repulsive_charge: float = 0.25      # with the skinned hand (README, Design choices: Tactile skins); plain 0.5
    softening: float = 0.005
    deletion_radius: float = 0.015
    explored_radius: float = 0.010      # receiver dpf+refine 60 s, seeds 1-6: coverage@5mm mean 0.40 at 0.015
    repulsive_spacing: float = 0.004


@dataclass(frozen=True)
class ObjectEstimate:
    """Rough object pose and size, as a camera would give it: box centre, orientation (xyzw), extents."""

    center: np.ndarray
    orientation: np.ndarray
    size: np.ndarray

    def corrupted(self, rng, position_noise, orientation_noise, size_noise):
        """A copy with Gaussian noise: position [m], rotation angle about a random axis [rad], relative size."""
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        rotation = (Rotation.from_rotvec(axis * rng.normal(0.0, orientation_noise))
                    * Rotation.from_quat(self.orientation))
        size = self.size * np.clip(1.0 + rng.normal(0.0, size_noise, 3), 0.5, 1.5)
        return ObjectEstimate(self.center + rng.normal(0.0, position_noise, 3), rotation.as_quat(), size)


class SourceGrid:
    """The lattice of the initial attractive sources: a uniform grid filling the estimated box grown by ``margin``,
    along the estimate's axes; ``grow`` extends the box where contacts show the object reaches beyond it.

    The estimate is a camera's guess; when it lies a few centimetres off, the box misses part of the object and
    no source ever draws a fingertip there. A contact within ``band`` of a face of the box means the surface
    comes that close to the face and may go on beyond it, so the lattice gains a slab on that face. ``points``
    stays the initial lattice (the random baseline draws its targets from it); ``grow`` returns the new points.
    """

    def __init__(self, estimate, spacing, margin):
        self.spacing = float(spacing)
        self._rotation = Rotation.from_quat(estimate.orientation)
        self._center = np.asarray(estimate.center, dtype=float)
        axes = self.axes(estimate.size, spacing, margin)
        self._origin = np.array([a[0] for a in axes])    # local coordinate of lattice index 0 per axis
        self.lower = np.zeros(3, dtype=int)               # inclusive lattice index range per axis
        self.upper = np.array([len(a) - 1 for a in axes])
        self._initial = np.stack([self.lower, self.upper], axis=1)
        self.points = self._lattice(axes)

    @staticmethod
    def counts(size, spacing, margin):
        """Lattice nodes per axis of a lattice of ``spacing`` filling a box of ``size`` grown by ``margin`` on
        every face (computed without building it: the field node checks a goal's grid size with it)."""
        return np.floor((np.asarray(size, dtype=float) + 2.0 * margin) / spacing + 1e-9).astype(int) + 1

    @classmethod
    def axes(cls, size, spacing, margin):
        """Local coordinates per axis of that lattice, centred in the box."""
        return [spacing * (np.arange(n) - (n - 1) / 2.0) for n in cls.counts(size, spacing, margin)]

    def _lattice(self, axes):
        """World positions of every combination of the local coordinates ``axes`` (one array per axis)."""
        local = np.stack(np.meshgrid(*axes, indexing='ij'), axis=-1).reshape(-1, 3)
        return self._rotation.apply(local) + self._center

    def grow(self, contacts, band, step, limit):
        """Extend the box by ``step`` on every face that one of ``contacts`` (n×3) lies within ``band`` of or
        beyond, each face at most ``limit`` beyond the initial box; return the new lattice points (m×3)."""
        contacts = np.asarray(contacts, dtype=float).reshape(-1, 3)
        if not len(contacts):
            return np.zeros((0, 3))
        local = self._rotation.inv().apply(contacts - self._center)
        slab, room = max(1, int(round(step / self.spacing))), int(np.floor(limit / self.spacing + 1e-9))
        added = []
        for axis in range(3):
            for side, bound, sign in ((0, self.lower, -1), (1, self.upper, 1)):
                face = self._origin[axis] + self.spacing * bound[axis]
                grown = sign * (bound[axis] - self._initial[axis, side])
                if grown >= room or not np.any(sign * (local[:, axis] - face) > -band):
                    continue
                count = min(slab, room - grown)
                lower, upper = self.lower.copy(), self.upper.copy()
                if side:
                    lower[axis], upper[axis] = bound[axis] + 1, bound[axis] + count
                else:
                    lower[axis], upper[axis] = bound[axis] - count, bound[axis] - 1
                bound[axis] += sign * count
                added.append(self._lattice([self._origin[k] + self.spacing * np.arange(lower[k], upper[k] + 1)
                                            for k in range(3)]))
        return np.vstack(added) if added else np.zeros((0, 3))


def tangential(velocities, normals, in_contact):
    """Remove the component that drives an in-contact RCP into the surface (outward normals)."""
    velocities = np.array(velocities, dtype=float)
    into = np.einsum('ij,ij->i', velocities, normals)
    mask = np.asarray(in_contact) & (into < 0.0)
    velocities[mask] -= into[mask, None] * normals[mask]
    return velocities


class DynamicPotentialField:
    """Attractive and repulsive sources, the field they make, and the exploration update rules."""

    def __init__(self, attractive_positions, config=FieldConfig()):
        self.config = config
        self.attractive = np.asarray(attractive_positions, dtype=float).reshape(-1, 3)
        # Per attractive source: its own deletion and explored radius (columns), NaN for the configured ones.
        self._own_radii = np.full((len(self.attractive), 2), np.nan)
        self.repulsive = np.zeros((0, 3))
        self.repulsive_normals = np.zeros((0, 3))   # the sensed outward normal of each repulsive source

    def _charged_sources(self, invert_attractive):
        c = self.config
        attractive = c.attractive_charge if invert_attractive else -c.attractive_charge
        return (self.attractive, attractive), (self.repulsive, c.repulsive_charge)

    def potential(self, positions, invert_attractive=False):
        """Phi at each row of ``positions`` (attractive sources made repulsive when ``invert_attractive``)."""
        c = self.config
        positions = np.atleast_2d(positions)
        total = np.zeros(len(positions))
        for sources, charge in self._charged_sources(invert_attractive):
            if len(sources):
                r = np.sqrt(((positions[:, None, :] - sources[None]) ** 2).sum(-1) + c.softening ** 2)
                total += charge * (1.0 / r).sum(axis=1)
        return total

    def gradient(self, positions, invert_attractive=False):
        """grad Phi at each row of ``positions`` (analytic)."""
        c = self.config
        positions = np.atleast_2d(positions)
        grad = np.zeros_like(positions, dtype=float)
        for sources, charge in self._charged_sources(invert_attractive):
            if len(sources):
                # Per coordinate with the sources along the inner axis (see squared_distances); the cumulative
                # sum adds the sources' terms in their order, as the einsum it replaced did: the same figures.
                dx, dy, dz = _offsets(positions.T, np.ascontiguousarray(sources.T))
                r2 = _sum_of_squares(dx, dy, dz) + c.softening ** 2
                weight = 1.0 / (r2 * np.sqrt(r2))
                grad -= charge * np.stack([np.cumsum(weight * d, axis=1)[:, -1] for d in (dx, dy, dz)], axis=1)
        return grad

    def velocities(self, positions, invert_attractive=False):
        """v = -k_v grad Phi, each limited to ``max_speed``."""
        v = -self.config.gain * self.gradient(positions, invert_attractive)
        speed = np.linalg.norm(v, axis=1, keepdims=True)
        return np.where(speed > self.config.max_speed, v * self.config.max_speed / np.maximum(speed, 1e-12), v)

    def add_attractive(self, positions, deletion_radius=None, explored_radius=None):
        """Insert attractive sources; radii given [m] replace the configured ones for them."""
        positions = np.asarray(positions, dtype=float).reshape(-1, 3)
        self.attractive = np.vstack([self.attractive, positions])
        own = [np.nan if radius is None else float(radius) for radius in (deletion_radius, explored_radius)]
        self._own_radii = np.vstack([self._own_radii, np.tile(own, (len(positions), 1))])

    def observe(self, rcp_positions, rcp_in_contact, contact_positions, contact_normals=None):
        """Apply the update rules for one step; return (number of attractive deleted, indices of the contacts
        that became repulsive sources). ``contact_normals`` (one per contact) are kept with the new sources in
        ``repulsive_normals`` (zeros when not given)."""
        c = self.config
        before = len(self.attractive)
        free = np.asarray(rcp_positions, dtype=float).reshape(-1, 3)[~np.asarray(rcp_in_contact, dtype=bool)]
        contacts = np.asarray(contact_positions, dtype=float).reshape(-1, 3)
        if len(self.attractive):
            keep = np.ones(len(self.attractive), dtype=bool)
            for column, (probes, radius) in enumerate(((free, c.deletion_radius), (contacts, c.explored_radius))):
                if len(probes):  # a handful of probes: a dense distance matrix beats building a tree
                    own = self._own_radii[:, column]
                    limit = np.where(np.isfinite(own), own, radius)
                    keep &= min_squared_distance(self.attractive, probes) >= limit ** 2
            self.attractive = self.attractive[keep]
            self._own_radii = self._own_radii[keep]
        # A contact far enough from the known sources may still be too close to one inserted before it this step.
        spacing2 = c.repulsive_spacing ** 2
        far = min_squared_distance(contacts, self.repulsive) >= spacing2 if len(self.repulsive) \
            else np.ones(len(contacts), dtype=bool)
        inserted = []
        for index in np.flatnonzero(far):
            if inserted and min_squared_distance(contacts[[index]], contacts[inserted])[0] < spacing2:
                continue
            inserted.append(int(index))
        self.repulsive = np.vstack([self.repulsive, contacts[inserted]])
        normals = np.zeros_like(contacts) if contact_normals is None else \
            np.asarray(contact_normals, dtype=float).reshape(-1, 3)
        self.repulsive_normals = np.vstack([self.repulsive_normals, normals[inserted]])
        return before - len(self.attractive), inserted


def squared_distances(points, probes):
    """Squared distances (n×m) between the rows of ``points`` (n×3) and ``probes`` (m×3).

    Per coordinate, with n or m along the rows' inner axis, whichever is longer: numpy broadcasts and reduces
    along a 3-long innermost axis (an n×m×3 offset array) five to ten times slower for the field's thousands
    of sources against a handful of fingertips. The terms are summed x + z, then + y, as numpy's einsum over
    that axis did, so the figures are the same to the last bit (runs stay reproducible across the change).
    """
    if len(probes) > len(points):
        return _squared_distances(points.T, np.ascontiguousarray(probes.T))
    return _squared_distances(probes.T, np.ascontiguousarray(points.T)).T


def _offsets(rows, columns):
    """(dx, dy, dz), each a×b, from the points of coordinate rows ``columns`` (3×b) to those of ``rows`` (3×a)."""
    return [rows[axis][:, None] - columns[axis] for axis in range(3)]


def _sum_of_squares(dx, dy, dz):
    """dx² + dy² + dz² elementwise, summed x + z, then + y: the order of numpy's einsum (squared_distances)."""
    return (dx * dx + dz * dz) + dy * dy


def _squared_distances(rows, columns):
    """a×b squared distances between the points of coordinate rows ``rows`` (3×a) and ``columns`` (3×b)."""
    return _sum_of_squares(*_offsets(rows, columns))


def min_squared_distance(points, probes):
    """Per row of ``points`` (n×3), the squared distance to the nearest of ``probes`` (m×3, m > 0)."""
    return squared_distances(points, probes).min(axis=1)
