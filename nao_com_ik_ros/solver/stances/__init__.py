"""Stances and their postures: the request's stance, each posture as a function of the torso
position (and, planted, of the torso yaw and HipYawPitch), its constraints, the support polygon."""
