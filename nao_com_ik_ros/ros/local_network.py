"""Keeping the DDS traffic of tests, ``make run`` and benchmarks on this machine.

``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` makes rmw announce and look for peers on this
host only (without it Fast DDS multicasts discovery on every interface), and a domain id of
their own keeps parallel runs apart. rcl reads both when a context is initialised, so call
:func:`keep_traffic_local` before ``rclpy.init``. Nothing here is applied implicitly: a
user's own nodes keep whatever environment the user gave them.
"""
from __future__ import annotations

import os
import random
from typing import MutableMapping, Optional

DISCOVERY_RANGE_VARIABLE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
DOMAIN_VARIABLE = "ROS_DOMAIN_ID"
MAX_DOMAIN_ID = 101  #: the highest id every rmw accepts on Linux with default ports


def random_domain_id(rng: Optional[random.Random] = None) -> int:
    """A domain id in 1..101."""
    return (rng or random).randint(1, MAX_DOMAIN_ID)


def keep_traffic_local(domain_id: int,
                       environment: Optional[MutableMapping[str, str]] = None) -> MutableMapping[str, str]:
    """Set the localhost discovery range and ``domain_id`` in ``environment`` (default: this
    process's, which child processes inherit); returns that mapping."""
    if not 0 <= int(domain_id) <= MAX_DOMAIN_ID:
        raise ValueError(f"domain id must be in 0..{MAX_DOMAIN_ID}, got {domain_id}")
    env = os.environ if environment is None else environment
    env[DISCOVERY_RANGE_VARIABLE] = "LOCALHOST"
    env[DOMAIN_VARIABLE] = str(int(domain_id))
    return env


def watch_hint(domain_id: int) -> str:
    """How to watch a local run from another shell."""
    return (f"{DOMAIN_VARIABLE}={domain_id} {DISCOVERY_RANGE_VARIABLE}=LOCALHOST "
            f"ros2 topic echo /nao_sim/com")
