"""Superquadric fitting, surface reconstruction and recognition from tactile point sets (see README)."""
