"""Helpers for the tests of the ROS layer (``test_ros_*.py``) on the DDS backend.

Every test that touches DDS uses its own domain id from ``DOMAIN_IDS`` and the loopback-only
Cyclone config, so test runs never hear each other or the network.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import struct
import time
from typing import Callable, Iterator, Optional, Sequence

ROOT = pathlib.Path(__file__).resolve().parents[1]
LOOPBACK_CONFIG = ROOT / "config" / "cyclonedds_loopback.xml"

# Before any participant exists: Cyclone reads CYCLONEDDS_URI when it creates a domain.
os.environ["CYCLONEDDS_URI"] = LOOPBACK_CONFIG.as_uri()

from nao_com_ik_ros.ros import dds  # noqa: E402
from nao_com_ik_ros.ros.dds import msg_types  # noqa: E402

# The Jazzy hashes, as DESIGN §5 lists them (from Jazzy's generated type descriptions).
JAZZY_TYPE_HASHES = {
    msg_types.Time: "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
    msg_types.Header: "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
    msg_types.Float64: "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a",
    msg_types.PointStamped: "RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897",
    msg_types.QuaternionStamped: "RIHS01_381add86c6c3160644d228ca342182c7fd6c7fab11c7a85ad817a9cc22dbac6e",
    msg_types.JointState: "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
    msg_types.DiagnosticArray: "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
    msg_types.ParticipantEntitiesInfo:
        "RIHS01_91a0593bacdcc50ea9bdcf849a938b128412cc1ea821245c663bcd26f83c295e",
    # Not in DESIGN, but public in Jazzy's generated code (geometry_msgs/Point's EXPECTED_HASH).
    msg_types.Point: "RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881",
}

DOMAIN_IDS = {
    # One id per DDS-using test of the test_ros_* files (40..79 are theirs), so no two of
    # them share a domain, even when two test runs overlap.
    "round_trip": 40, "sensor_qos": 41, "qos_mismatch": 42, "timers": 43, "yaml_params": 44,
    "cli_params": 45, "namespace_remap": 46, "node_remap": 47, "topic_remap": 48,
    "discovery": 50, "type_hash_user_data": 51, "two_process": 52, "default_context": 53,
    "transient_local": 54, "destroy": 55, "timer_cancel": 56, "participant_user_data": 59,
    "publish_bytes": 60, "signal_shutdown": 61, "spin_once_timeout": 62, "logging": 63,
    "executor_wake": 64, "set_parameters": 65, "config_check": 66,
}


@contextlib.contextmanager
def dds_context(domain: str, args: Optional[Sequence[str]] = None) -> Iterator[dds.Context]:
    """An initialised DDS-backend context on the named test's domain, shut down afterwards."""
    context = dds.Context()
    context.init(list(args) if args is not None else [], domain_id=DOMAIN_IDS[domain])
    try:
        yield context
    finally:
        context.try_shutdown()


def spin_until(executor: dds.SingleThreadedExecutor, condition: Callable[[], bool],
               timeout_sec: float = 5.0) -> bool:
    """Spin ``executor`` until ``condition()`` holds or ``timeout_sec`` [s] pass."""
    deadline = time.monotonic() + timeout_sec
    while not condition():
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            return False
        executor.spin_once(timeout_sec=min(remaining, 0.05))
    return True


def spin_for(executor: dds.SingleThreadedExecutor, duration_sec: float) -> None:
    """Spin ``executor`` for ``duration_sec`` [s]."""
    deadline = time.monotonic() + duration_sec
    while (remaining := deadline - time.monotonic()) > 0:
        executor.spin_once(timeout_sec=remaining)


class CdrWriter:
    """Little-endian plain CDR (XCDR1) written field by field, from the rules themselves.

    Primitives are aligned to their size relative to the start of the payload (the byte
    after the 4-byte encapsulation header); strings are uint32 length including the NUL,
    the bytes, then the NUL; sequences are a uint32 count then the elements.
    """

    HEADER = bytes([0x00, 0x01, 0x00, 0x00])  # CDR_LE, options 0

    def __init__(self) -> None:
        self.payload = bytearray()

    def _align(self, size: int) -> None:
        while len(self.payload) % size:
            self.payload.append(0)

    def octet(self, value: int) -> "CdrWriter":
        self.payload += struct.pack("<B", value)
        return self

    def int32(self, value: int) -> "CdrWriter":
        self._align(4)
        self.payload += struct.pack("<i", value)
        return self

    def uint32(self, value: int) -> "CdrWriter":
        self._align(4)
        self.payload += struct.pack("<I", value)
        return self

    def float64(self, value: float) -> "CdrWriter":
        self._align(8)
        self.payload += struct.pack("<d", value)
        return self

    def string(self, value: str) -> "CdrWriter":
        data = value.encode("utf-8") + b"\x00"
        self.uint32(len(data))
        self.payload += data
        return self

    def float64_sequence(self, values: Sequence[float]) -> "CdrWriter":
        self.uint32(len(values))
        for v in values:
            self.float64(v)
        return self

    def string_sequence(self, values: Sequence[str]) -> "CdrWriter":
        self.uint32(len(values))
        for v in values:
            self.string(v)
        return self

    def header(self, sec: int, nanosec: int, frame_id: str) -> "CdrWriter":
        return self.int32(sec).uint32(nanosec).string(frame_id)

    def bytes(self) -> bytes:
        return self.HEADER + bytes(self.payload)
