"""Whether a stance admits any posture: necessary conditions from the geometry, joint-space
samples of both legs, and the verdict drawn from them."""
