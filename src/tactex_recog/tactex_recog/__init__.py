"""Superquadric fitting, surface reconstruction and recognition from tactile point sets. Capability arrives with its issue; see README."""
