"""Object recognition from a tactile point set: a model database and nearest-neighbour classification.

A tactile model is the superquadric fit, the Poisson surface and the descriptors of one oriented point set
(:func:`tactile_model`). The database holds labelled descriptors learned from explorations; a query is
compared block by block (D2, normal angles, spherical-harmonic spectrum, superquadric), each block distance
divided by that block's median distance within the database so that no block dominates by its units.
"""

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tactex_recog.descriptors import Descriptor, DescriptorConfig, describe
from tactex_recog.reconstruction import PoissonConfig, check_oriented_points, poisson_surface
from tactex_recog.superquadric import fit_superquadric

DATABASE_FORMAT = 'tactex-recog-db'
DATABASE_VERSION = 1
MIN_POINTS = 30


@dataclass(frozen=True)
class TactileModel:
    """Superquadric fit, reconstructed surface (trimesh) and descriptor of one oriented point set."""

    fit: object
    mesh: object
    descriptor: Descriptor


def tactile_model(points, normals, poisson=PoissonConfig(), descriptor=DescriptorConfig(), seed=0):
    """Build the :class:`TactileModel` of an oriented set (N×3 points, outward normals).

    Raises ValueError for fewer than MIN_POINTS or non-finite points, or bad configs.
    """
    points, normals = check_oriented_points(points, normals, MIN_POINTS)
    fit = fit_superquadric(points, normals, seed=seed)
    mesh = poisson_surface(points, normals, poisson, prior=fit)
    return TactileModel(fit=fit, mesh=mesh, descriptor=describe(mesh, fit, descriptor))


def _block_vectors(descriptor):
    """The vectors compared per block; superquadric sizes in log scale (relative size differences)."""
    sq = descriptor.superquadric
    return {'d2': descriptor.d2, 'angles': descriptor.angles, 'spherical': descriptor.spherical,
            'superquadric': np.concatenate([np.log(np.maximum(sq[:3], 1e-4)), sq[3:]])}


def _block_distance(name, a, b):
    if a.shape != b.shape:
        raise ValueError(f"descriptor block '{name}' has {a.size} values, the database {b.size}")
    # Histograms compare by L1 (the earth-mover-free standard for shape distributions), the rest by L2.
    return float(np.abs(a - b).sum()) if name in ('d2', 'angles') else float(np.linalg.norm(a - b))


@dataclass(frozen=True)
class Recognition:
    """Answer of :meth:`ModelDatabase.recognize`: best label, its confidence in [0, 1], and every label
    ranked by distance as (label, confidence, distance)."""

    label: str
    confidence: float
    ranking: tuple


class ModelDatabase:
    """Labelled descriptors learned from explorations."""

    def __init__(self, entries=(), weights=None):
        self.entries = list(entries)  # dicts: label, source, descriptor
        self.weights = dict(weights or {name: 1.0 for name in Descriptor.BLOCKS})
        self._scales = None

    def add(self, label, descriptor, source=''):
        """Add one labelled descriptor."""
        if not label:
            raise ValueError('a database entry needs a non-empty label')
        self.entries.append({'label': str(label), 'source': str(source), 'descriptor': descriptor})
        self._scales = None

    @property
    def labels(self):
        """Sorted distinct labels."""
        return sorted({entry['label'] for entry in self.entries})

    def _block_scales(self):
        """Median distance of each block over all entry pairs (1 when there are fewer than two entries)."""
        if self._scales is None:
            vectors = [_block_vectors(entry['descriptor']) for entry in self.entries]
            self._scales = {}
            for name in Descriptor.BLOCKS:
                pairs = [_block_distance(name, a[name], b[name])
                         for i, a in enumerate(vectors) for b in vectors[i + 1:]]
                median = float(np.median(pairs)) if pairs else 1.0
                self._scales[name] = median if median > 0.0 else 1.0
        return self._scales

    def distance(self, a, b):
        """Weighted sum of scaled block distances between two descriptors."""
        scales = self._block_scales()
        va, vb = _block_vectors(a), _block_vectors(b)
        return sum(self.weights[name] * _block_distance(name, va[name], vb[name]) / scales[name]
                   for name in Descriptor.BLOCKS)

    def _temperature(self):
        """Median leave-one-out distance of an entry to its nearest entry of the same label: the softmax's
        distance scale (a label that distance further than the best weighs 1/e of it)."""
        nearest = []
        for i, entry in enumerate(self.entries):
            same = [self.distance(entry['descriptor'], other['descriptor'])
                    for j, other in enumerate(self.entries) if j != i and other['label'] == entry['label']]
            if same:
                nearest.append(min(same))
        value = float(np.median(nearest)) if nearest else 1.0
        return value if value > 0.0 else 1.0

    def recognize(self, descriptor):
        """Nearest-neighbour label of ``descriptor`` with a softmax confidence over per-label distances."""
        if not self.entries:
            raise ValueError('the model database is empty')
        best = {}
        for entry in self.entries:
            d = self.distance(descriptor, entry['descriptor'])
            best[entry['label']] = min(d, best.get(entry['label'], np.inf))
        labels = sorted(best, key=best.get)
        distances = np.array([best[label] for label in labels])
        weights = np.exp(-(distances - distances[0]) / self._temperature())
        confidences = weights / weights.sum()
        ranking = tuple((label, float(c), float(d)) for label, c, d in zip(labels, confidences, distances))
        return Recognition(label=labels[0], confidence=float(confidences[0]), ranking=ranking)

    def save(self, path):
        """Write the database as JSON."""
        data = {'format': DATABASE_FORMAT, 'version': DATABASE_VERSION, 'weights': self.weights,
                'entries': [{'label': e['label'], 'source': e['source'], 'descriptor': e['descriptor'].to_dict()}
                            for e in self.entries]}
        Path(path).write_text(json.dumps(data, indent=1), encoding='utf-8')

    @classmethod
    def load(cls, path):
        """Read a database written by :meth:`save`; raises ValueError naming what is wrong."""
        try:
            data = json.loads(Path(path).read_text(encoding='utf-8'))
        except FileNotFoundError:
            raise ValueError(f'model database not found: {path}') from None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
            raise ValueError(f'model database {path} is not readable JSON: {error}') from None
        if not isinstance(data, dict) or data.get('format') != DATABASE_FORMAT:
            raise ValueError(f'{path} is not a tactex recognition database')
        if data.get('version') != DATABASE_VERSION:
            raise ValueError(f'{path}: unsupported database version {data.get("version")}')
        weights, entries = data.get('weights', {}), data.get('entries', [])
        if not isinstance(entries, list):
            raise ValueError(f'{path}: entries must be a list, got {type(entries).__name__}')
        if not isinstance(weights, dict) or set(weights) != set(Descriptor.BLOCKS) or not all(
                isinstance(w, (int, float)) and np.isfinite(w) and w >= 0 for w in weights.values()):
            raise ValueError(f'{path}: weights must give a finite non-negative value for each of '
                             f'{", ".join(Descriptor.BLOCKS)}')
        database = cls(weights=weights)
        for index, entry in enumerate(entries):
            try:
                database.add(entry['label'], Descriptor.from_dict(entry['descriptor']), entry.get('source', ''))
            except (AttributeError, KeyError, TypeError, ValueError) as error:
                raise ValueError(f'{path}: entry {index}: {error}') from None
        return database
