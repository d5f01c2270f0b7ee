"""Test-session settings: all DDS discovery stays on this host.

rcl reads ROS_AUTOMATIC_DISCOVERY_RANGE when a context is initialised, so setting it here,
before any test creates one, covers in-process nodes; subprocess nodes inherit it.
"""
import os
import sys
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; the range above replaces it
sys.path.insert(0, str(Path(__file__).resolve().parent))
