"""Nothing of the tests' DDS traffic leaves this host.

Captures the loopback and an external interface with tcpdump while a node runs on a test
domain in the test environment (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, set by
conftest.py): its discovery shows on loopback (so the capture and its filter work) and
nothing on the external interface. Skipped where tcpdump is missing, capturing is not
permitted, or the host has no external interface.
"""
from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys
import time

import pytest

from helpers_node_ros import ROOT, next_domain_id, node_env

NODE_SECONDS = 3.0


def external_interfaces() -> list[str]:
    names = []
    for path in pathlib.Path("/sys/class/net").glob("*"):
        if path.name == "lo":
            continue
        try:
            if (path / "operstate").read_text().strip() == "up":
                names.append(path.name)
        except OSError:
            pass
    return names


def capture(interface: str, domain: int) -> subprocess.Popen:
    """tcpdump of ``domain``'s RTPS ports on ``interface``, one line per packet."""
    # RTPS ports (spec 9.6.1.1): multicast 7400 + 250 d, unicast 7410 + 250 d + 2 p, p < 120.
    base = 7400 + 250 * domain
    return subprocess.Popen(
        ["tcpdump", "-i", interface, "-n", "-l", "-q", f"udp and portrange {base}-{base + 249}"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def packets(process: subprocess.Popen) -> int:
    process.terminate()
    out, _ = process.communicate(timeout=10)
    return len([line for line in out.splitlines() if line.strip()])


@pytest.mark.skipif(shutil.which("tcpdump") is None, reason="tcpdump is not installed")
@pytest.mark.skipif(os.geteuid() != 0, reason="capturing needs root")
def test_discovery_stays_on_loopback():
    interfaces = external_interfaces()
    if not interfaces:
        pytest.skip("no external interface is up")
    domain = next_domain_id()
    assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
    loopback, external = capture("lo", domain), capture(interfaces[0], domain)
    time.sleep(1.0)
    for process in (loopback, external):
        if process.poll() is not None:
            pytest.skip(f"tcpdump cannot capture here: {process.stderr.read().strip()}")
    code = ("import rclpy, time\nrclpy.init()\nnode = rclpy.create_node('hygiene_probe')\n"
            f"end = time.monotonic() + {NODE_SECONDS}\n"
            "while time.monotonic() < end:\n    rclpy.spin_once(node, timeout_sec=0.1)\n"
            "node.destroy_node()\nrclpy.shutdown()\n")
    subprocess.run([sys.executable, "-c", code], env=node_env(domain), cwd=ROOT, check=True, timeout=60)
    time.sleep(0.5)
    on_loopback, on_external = packets(loopback), packets(external)
    assert on_loopback > 0, "the capture saw no discovery at all"
    assert on_external == 0, f"{on_external} packets of the test domain on {interfaces[0]}"
