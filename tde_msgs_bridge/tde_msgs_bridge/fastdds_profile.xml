<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile the project's processes load by default (FASTRTPS_DEFAULT_PROFILES_FILE, set by
  tde_msgs_bridge.ros_env.apply_ros_defaults unless already set) for a discovery range other than
  LOCALHOST, which loads fastdds_loopback.xml instead (this writer timing, and every socket on
  127.0.0.1). It sets two writer timings and the participants' lease, nothing about how
  discovery finds peers or about transports.

  nackSupressionDuration: Fast DDS's default is 0, so after every sample sent to a reliable reader
  the writer re-arms a zero-length timer and wakes its event thread, which then contends for the
  writer's mutex. At 1 kHz that is two thread hand-offs per publish and per reader. With 10 ms the
  timer stays armed and the event thread wakes at most 100 times a second per reader. The cost: a
  NACK for a sample sent less than 10 ms ago is ignored, and answered at the next heartbeat, so a
  lost sample is repaired up to 10 ms later; none is dropped (the QoS stays reliable).

  heartbeatPeriod 100 ms (Fast DDS's default: 3 s). A reader acknowledges what it has when a
  heartbeat asks, and a writer repairs a loss the reader reports then. With 3 s, a node's
  shutdown (node_runner.shutdown, which waits until its reliable messages are acknowledged) waited
  about 2 s for the last messages of a run, every one of them delivered. The cost: each reliable
  writer sends each matched reader a heartbeat 10 times a second, next to 1 kHz of data.

  leaseDuration 5 s (Fast DDS's default: 20 s), announced every second: a killed process's
  participant, and its publishers, leave every other node's graph within 5 s. The controller
  claims the command topic only when no other node publishes it, and the simulator and the
  controller take a second command or state publisher as a fault (tde_msgs_bridge.ownership), so
  a controller restarted after a crash waits for the dead one's publisher to go. The cost: a
  process that runs not at all for over 5 s is dropped by its peers and rediscovered after.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="tde_default_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>5</sec><nanosec>0</nanosec></leaseDuration>
          <leaseAnnouncement><sec>1</sec><nanosec>0</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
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
