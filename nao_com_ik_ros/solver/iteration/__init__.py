"""The iteration of every stance: eq. 8 with Broyden's correction, the constrained step on
the linearised limits, the constrained search, restarts from sampled postures."""
