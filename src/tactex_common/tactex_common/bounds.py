"""Bounds the nodes' input checks share (pure)."""

import numpy as np

# No point of the hand's world lies farther from the origin on any axis [m]. Finite values beyond it are bad
# input, and huge ones overflow what the nodes compute from them (the field's squared distances, the point set's
# hash cells, open3d's Poisson reconstruction).
MAX_COORDINATE = 1e3
# No point of the hand moves faster [m/s]; finite velocities beyond it are bad input, and huge ones overflow the
# controller's squared velocities into NaN joint commands.
MAX_SPEED = 1e3
# A unit vector or quaternion further than this from unit length is malformed (PyBullet's are unit to 1e-15).
UNIT_TOLERANCE = 1e-3


def unit_rows(vectors):
    """(unit rows N×3, lengths N) of the N×3 ``vectors``, also of rows whose squared length overflows
    (components beyond ~1e154: measured scaled by their largest component); a zero row stays zero, length 0."""
    vectors = np.asarray(vectors, dtype=float)
    with np.errstate(over='ignore'):  # the overflowing rows are measured again below
        lengths = np.linalg.norm(vectors, axis=1)
    overflow = ~np.isfinite(lengths) & np.all(np.isfinite(vectors), axis=1)
    if np.any(overflow):
        largest = np.max(np.abs(vectors[overflow]), axis=1)
        lengths[overflow] = largest * np.linalg.norm(vectors[overflow] / largest[:, None], axis=1)
    units = np.divide(vectors, lengths[:, None], out=np.zeros_like(vectors), where=lengths[:, None] > 0)
    return units, lengths
