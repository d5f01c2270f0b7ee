"""Rotations, whole-body forward kinematics and centre of mass."""
