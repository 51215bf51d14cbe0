<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (tde_msgs_bridge.ros_env): every
  socket on 127.0.0.1, samples through shared memory.

  Why a profile: for LOCALHOST, rmw_fastrtps (Jazzy) clears the multicast locators and adds
  127.0.0.1 as a peer, but it also adds a UDPv4 transport of its own with no interface list, so each
  participant still binds UDP sockets on 0.0.0.0 and on every interface's address. This profile does
  what rmw's LOCALHOST does (unicast discovery to the peers on 127.0.0.1, up to 32 participants,
  no multicast) with the UDPv4 transport restricted to the loopback interface, and ros_env then sets
  the range to SYSTEM_DEFAULT, the one for which rmw leaves the profile's transports alone.
  It interoperates with nodes started with plain LOCALHOST (a driver, a ros2 CLI) on this host.

  The data_writer element and the lease are those of fastdds_profile.xml (see there);
  tests/test_network.py checks that they are the same.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>tde_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>tde_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="tde_loopback_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>5</sec><nanosec>0</nanosec></leaseDuration>
          <leaseAnnouncement><sec>1</sec><nanosec>0</nanosec></leaseAnnouncement>
        </discovery_config>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
      <userTransports>
        <transport_id>tde_udp_loopback</transport_id>
        <transport_id>tde_shm</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="tde_default_data_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
      <nackSupressionDuration>
        <sec>0</sec>
        <nanosec>10000000</nanosec>
      </nackSupressionDuration>
    </times>
  </data_writer>
</profiles>
