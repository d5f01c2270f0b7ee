"""ROS 2 graph presence: the ``ros_discovery_info`` topic that makes ``ros2 node list`` see us.

rmw implementations share one DDS participant per context and announce, on the DDS topic
``ros_discovery_info`` (no ``rt`` prefix), a ``ParticipantEntitiesInfo``: the participant's
GUID and, per ROS node, its namespace, name and the GUIDs of its readers and writers.
The writer is reliable, transient-local, keep-last-1, so late joiners get the latest state;
it is republished whenever a node or an endpoint comes or goes.
"""

from __future__ import annotations

import uuid
from dataclasses import dataclass, field
from typing import Iterable, List

from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.topic import Topic

from ..type_hash import user_data_for_type_hash
from .entities import delete_entity
from .msg_types import Gid, NodeEntitiesInfo, ParticipantEntitiesInfo
from .qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, to_cyclone_qos
from .type_support import type_support_for

DISCOVERY_TOPIC = "ros_discovery_info"

DISCOVERY_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL)


def gid_of(guid: uuid.UUID) -> Gid:
    """rmw GID of a DDS entity: its 16-byte GUID (prefix + entity id, network order)."""
    return Gid(data=guid.bytes)


@dataclass
class NodeEntities:
    """What the graph needs to know about one node."""

    namespace: str
    name: str
    reader_guids: List[uuid.UUID] = field(default_factory=list)
    writer_guids: List[uuid.UUID] = field(default_factory=list)

    def to_msg(self) -> NodeEntitiesInfo:
        return NodeEntitiesInfo(
            node_namespace=self.namespace,
            node_name=self.name,
            reader_gid_seq=[gid_of(g) for g in self.reader_guids],
            writer_gid_seq=[gid_of(g) for g in self.writer_guids],
        )


class GraphPresence:
    """Owns the ``ros_discovery_info`` writer of one participant."""

    def __init__(self, participant: DomainParticipant) -> None:
        support = type_support_for(ParticipantEntitiesInfo)
        self._participant_gid = gid_of(participant.guid)
        self._topic = Topic(participant, DISCOVERY_TOPIC, ParticipantEntitiesInfo)
        self._writer = DataWriter(
            participant, self._topic,
            qos=to_cyclone_qos(DISCOVERY_QOS, is_writer=True,
                               user_data=user_data_for_type_hash(support.type_hash)))

    @property
    def writer(self) -> DataWriter:
        return self._writer

    def message_for(self, nodes: Iterable[NodeEntities]) -> ParticipantEntitiesInfo:
        return ParticipantEntitiesInfo(
            gid=self._participant_gid,
            node_entities_info_seq=[n.to_msg() for n in nodes],
        )

    def publish(self, nodes: Iterable[NodeEntities]) -> None:
        self._writer.write(self.message_for(nodes))

    def close(self) -> None:
        delete_entity(self._writer)
        delete_entity(self._topic)
