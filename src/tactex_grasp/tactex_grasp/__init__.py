"""Grasp affordances from tactile point sets. Capability arrives with its issue; see README."""
