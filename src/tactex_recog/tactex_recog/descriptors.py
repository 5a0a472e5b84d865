"""Rotation- and translation-invariant shape descriptors of a tactile model (paper section 5).

The sparse, irregular contact set is first interpolated by the Poisson surface; descriptors are computed
from area-uniform samples of that surface, so they do not follow the exploration's contact density:

- D2 shape distribution (Osada et al.): histogram of distances between random surface point pairs;
- histogram of the angles between the normals of the same pairs;
- spherical-harmonic energy spectrum (Kazhdan, Funkhouser, Rusinkiewicz 2003): a smooth function of the
  distance to the surface, restricted to concentric spheres about the centroid, expanded in spherical
  harmonics; the energy of each degree on each sphere does not change under rotation;
- superquadric parameters: sizes sorted by length, the two shape exponents.

Sizes are kept absolute (metres): objects differing only in scale are different objects here.
"""

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import trimesh
from scipy.spatial import cKDTree
from scipy.special import sph_harm_y


@dataclass(frozen=True)
class DescriptorConfig:
    """Sampling and binning of the descriptors (all lengths in metres)."""

    samples: int = 2048
    pairs: int = 20000
    d2_bins: int = 32
    d2_max: float = 0.25
    angle_bins: int = 16
    shells: int = 8
    shell_max: float = 0.12
    sh_degree: int = 8
    sh_sigma: float = 0.004
    seed: int = 0


@dataclass
class Descriptor:
    """The descriptor blocks of one tactile model, as flat float arrays."""

    d2: np.ndarray
    angles: np.ndarray
    spherical: np.ndarray
    superquadric: np.ndarray

    BLOCKS = ('d2', 'angles', 'spherical', 'superquadric')

    def to_dict(self):
        """JSON-ready dict of the blocks."""
        return {name: [float(v) for v in getattr(self, name)] for name in self.BLOCKS}

    @classmethod
    def from_dict(cls, data):
        """Inverse of :meth:`to_dict`; raises ValueError on missing or non-finite blocks."""
        try:
            blocks = {name: np.asarray(data[name], dtype=float) for name in cls.BLOCKS}
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f'descriptor lacks or mangles a block: {error}') from None
        if not all(np.all(np.isfinite(b)) and b.ndim == 1 for b in blocks.values()):
            raise ValueError('descriptor blocks must be finite 1-D arrays')
        return cls(**blocks)


def d2_and_angles(points, normals, config=DescriptorConfig()):
    """D2 distance histogram and normal-pair angle histogram (each sums to 1) of surface samples; distances beyond
    ``d2_max`` (an object larger than the hand explores) count in the last bin."""
    rng = np.random.default_rng(config.seed)
    first = rng.integers(len(points), size=config.pairs)
    second = rng.integers(len(points), size=config.pairs)
    distances = np.minimum(np.linalg.norm(points[first] - points[second], axis=1), config.d2_max)
    cosines = np.clip(np.sum(normals[first] * normals[second], axis=1), -1.0, 1.0)
    d2, _ = np.histogram(distances, bins=config.d2_bins, range=(0.0, config.d2_max))
    angles, _ = np.histogram(np.arccos(cosines), bins=config.angle_bins, range=(0.0, np.pi))
    return d2 / config.pairs, angles / config.pairs


@lru_cache(maxsize=4)
def _sphere_quadrature(degree):
    """Gauss–Legendre × uniform grid on the sphere, its weights, and the (complex) harmonics on it."""
    count = degree + 1
    nodes, weights = np.polynomial.legendre.leggauss(2 * count)
    theta = np.arccos(nodes)
    phi = np.linspace(0.0, 2.0 * np.pi, 4 * count, endpoint=False)
    theta_grid, phi_grid = np.meshgrid(theta, phi, indexing='ij')
    directions = np.stack([np.sin(theta_grid) * np.cos(phi_grid), np.sin(theta_grid) * np.sin(phi_grid),
                           np.cos(theta_grid)], axis=-1).reshape(-1, 3)
    quadrature = (weights[:, None] * np.full(len(phi), 2.0 * np.pi / len(phi))[None]).ravel()
    harmonics = [np.stack([sph_harm_y(l, m, theta_grid.ravel(), phi_grid.ravel()) for m in range(-l, l + 1)])
                 for l in range(degree + 1)]
    return directions, quadrature, harmonics


def spherical_harmonic_spectrum(points, config=DescriptorConfig()):
    """Shells × (degree + 1) energies (flattened) of exp(-d²/2σ²), d the distance to the surface samples."""
    directions, quadrature, harmonics = _sphere_quadrature(config.sh_degree)
    tree = cKDTree(points)
    center = points.mean(axis=0)
    radii = (np.arange(config.shells) + 0.5) * config.shell_max / config.shells
    spectrum = np.empty((config.shells, config.sh_degree + 1))
    for index, radius in enumerate(radii):
        distance, _ = tree.query(center + radius * directions)
        values = np.exp(-0.5 * (distance / config.sh_sigma) ** 2) * quadrature
        for degree, basis in enumerate(harmonics):
            spectrum[index, degree] = np.linalg.norm(np.conj(basis) @ values)
    return spectrum.ravel()


def superquadric_block(fit):
    """Sizes sorted longest first, then ε1, ε2 of a :class:`~tactex_recog.superquadric.SuperquadricFit`.

    Sorted without their axes because fits of one boxy object (ε1 ≈ ε2) take any of its axes as z. The exponents
    then no longer say which size they shape, so a round cylinder and an elliptic one of the same sizes share
    this block; the shape distributions and the spherical spectrum tell them apart.
    """
    return np.concatenate([np.sort(fit.model.sizes)[::-1], fit.model.epsilons])


def describe(mesh, fit, config=DescriptorConfig()):
    """All descriptor blocks of a reconstructed ``mesh`` (trimesh) and a superquadric ``fit``."""
    points, faces = trimesh.sample.sample_surface(mesh, config.samples, seed=config.seed)
    normals = mesh.face_normals[faces]
    d2, angles = d2_and_angles(points, normals, config)
    return Descriptor(d2=d2, angles=angles, spherical=spherical_harmonic_spectrum(points, config),
                      superquadric=superquadric_block(fit))
