"""The support polygon's functions under their first import path (``stances.support_polygon``
holds them): the node logic, the simulator and the figures import them from here."""
from .stances.support_polygon import (convex_hull, planted_stance_polygon, signed_distance,  # noqa: F401
                                      stability_margin, support_polygon)
