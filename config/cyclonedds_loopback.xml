<?xml version="1.0" encoding="UTF-8"?>
<!--
  Loopback-only Cyclone DDS configuration for tests and demos on one machine.
  Use:  export CYCLONEDDS_URI=file://$PWD/config/cyclonedds_loopback.xml
  Works for the DDS backend of nao_com_ik_ros and for ROS 2 nodes on rmw_cyclonedds_cpp.
  Discovery goes by unicast to 127.0.0.1 only (no multicast), so nothing leaves the host;
  pick a ROS_DOMAIN_ID per test run so runs never cross-talk.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Each participant takes the next free index; peers are probed at every index up to the maximum. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
