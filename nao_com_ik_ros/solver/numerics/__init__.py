"""Small numerical helpers shared by every layer: scalar/array math, 1–3 unknown linear systems."""
