"""Small helpers around cyclonedds entities."""

from __future__ import annotations

from typing import Any


def delete_entity(entity: Any) -> None:
    """Delete a cyclonedds entity now instead of at garbage collection.

    cyclonedds-python ties the DDS entity to the Python object's ``__del__``, which forgets
    the handle after the first call, so calling it early is safe and idempotent.
    """
    if entity is not None:
        entity.__del__()
