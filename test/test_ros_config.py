"""The loopback Cyclone config and the ROS environment variables of the DDS backend."""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import pytest

from nao_com_ik_ros.ros.dds import context as ros_context

from ros_testing import DOMAIN_IDS, LOOPBACK_CONFIG, ROOT

NS = {"c": "https://cdds.io/config"}


def test_loopback_config_content():
    root = ElementTree.parse(LOOPBACK_CONFIG).getroot()
    domain = root.find("c:Domain", NS)
    assert domain.get("Id") == "any"
    assert domain.find("c:General/c:Interfaces/c:NetworkInterface", NS).get("name") == "lo"
    assert domain.find("c:General/c:AllowMulticast", NS).text == "false"
    discovery = domain.find("c:Discovery", NS)
    assert discovery.find("c:ParticipantIndex", NS).text == "auto"
    assert int(discovery.find("c:MaxAutoParticipantIndex", NS).text) >= 16
    assert [p.get("address") for p in discovery.findall("c:Peers/c:Peer", NS)] == ["127.0.0.1"]


def _participant_in_subprocess(uri: str) -> subprocess.CompletedProcess:
    code = ("from nao_com_ik_ros.ros.dds.context import Context\n"
            f"c = Context(); c.init([], domain_id={DOMAIN_IDS['config_check']})\n"
            "c.participant(); print('participant ok'); c.shutdown()\n")
    env = dict(os.environ, CYCLONEDDS_URI=uri, NAO_COM_IK_BACKEND="dds",
               PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)


def test_cyclone_accepts_the_config_and_rejects_a_broken_one(tmp_path):
    # Cyclone validates the file against its schema: a wrong element fails participant creation,
    # so the good file passing means Cyclone 11 read and accepted every element of it.
    good = _participant_in_subprocess(LOOPBACK_CONFIG.as_uri())
    assert good.returncode == 0 and "participant ok" in good.stdout, good.stderr
    broken = tmp_path / "broken.xml"
    broken.write_text(LOOPBACK_CONFIG.read_text().replace(
        "<AllowMulticast>false</AllowMulticast>", "<AllowMulticast>false</AllowMulticast><Bogus/>"))
    bad = _participant_in_subprocess(broken.as_uri())
    assert bad.returncode != 0
    assert "CYCLONEDDS_URI" in bad.stderr    # the error says where to look


def test_domain_id_from_environment(monkeypatch):
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    assert ros_context.domain_id_from_environment() == 0
    monkeypatch.setenv("ROS_DOMAIN_ID", "")
    assert ros_context.domain_id_from_environment() == 0
    monkeypatch.setenv("ROS_DOMAIN_ID", " 42 ")
    assert ros_context.domain_id_from_environment() == 42
    context = ros_context.Context()
    context.init([])
    assert context.get_domain_id() == 42
    context.try_shutdown()
    explicit = ros_context.Context()
    explicit.init([], domain_id=7)      # init(domain_id=) wins over the environment
    assert explicit.get_domain_id() == 7
    explicit.try_shutdown()
    monkeypatch.setenv("ROS_DOMAIN_ID", "seven")
    with pytest.raises(ValueError, match="ROS_DOMAIN_ID"):
        ros_context.Context().init([])
    with pytest.raises(ValueError):
        ros_context.Context().init([], domain_id=300)
