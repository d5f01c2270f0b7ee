"""Which ROS layer this process uses: real rclpy, or the Cyclone DDS backend.

``NAO_COM_IK_BACKEND`` decides:
  * unset / ``auto``: rclpy when ``import rclpy`` works, otherwise DDS;
  * ``rclpy``: rclpy, and an ImportError when it is missing;
  * ``dds``: the DDS backend even where rclpy is installed.

Kept free of other imports so ``messages`` and ``conversions`` can ask it without cycles.
"""

from __future__ import annotations

import importlib.util
import os

BACKEND_ENV_VAR = "NAO_COM_IK_BACKEND"
RCLPY = "rclpy"
DDS = "dds"


def _select_backend() -> str:
    requested = os.environ.get(BACKEND_ENV_VAR, "").strip().lower()
    if requested not in ("", "auto", RCLPY, DDS):
        raise ImportError(
            f"{BACKEND_ENV_VAR}={requested!r} is not a backend: use 'rclpy', 'dds' or leave it unset"
        )
    if requested == DDS:
        return DDS
    if requested == RCLPY:
        try:
            import rclpy  # noqa: F401  (the import is the check)
        except ImportError as error:
            raise ImportError(
                f"{BACKEND_ENV_VAR}=rclpy but rclpy cannot be imported ({error}); "
                "source a ROS 2 Jazzy installation or use NAO_COM_IK_BACKEND=dds"
            ) from error
        return RCLPY
    # Auto: find_spec first, so a missing rclpy costs no failed import machinery; then a real
    # import, because a sourced-but-broken install (wrong Python) must fall back too.
    if importlib.util.find_spec("rclpy") is None:
        return DDS
    try:
        import rclpy  # noqa: F401,F811
    except ImportError:
        return DDS
    return RCLPY


BACKEND: str = _select_backend()
