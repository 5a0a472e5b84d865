"""Bounds the nodes' input checks share (pure)."""

# No point of the hand's world lies farther from the origin on any axis [m]. Finite values beyond it are bad
# input, and huge ones overflow what the nodes compute from them (the field's squared distances, the point set's
# hash cells, open3d's Poisson reconstruction).
MAX_COORDINATE = 1e3
# A unit vector or quaternion further than this from unit length is malformed (PyBullet's are unit to 1e-15).
UNIT_TOLERANCE = 1e-3
