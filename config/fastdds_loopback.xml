<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile that keeps every packet on 127.0.0.1 (the machines' network rule).
  - builtin transports off; one UDPv4 transport whitelisted to 127.0.0.1 plus shared memory;
  - default and metatraffic unicast locators and the initial peer all 127.0.0.1: with a
    unicast-only metatraffic locator list the 239.255.0.1 discovery multicast is not used;
  - maxInitialPeersRange 32: up to 32 participants per domain find each other on loopback.
  Used through FASTRTPS_DEFAULT_PROFILES_FILE / FASTDDS_DEFAULT_PROFILES_FILE (set by
  scripts/env.sh, and by flexarm_ros itself when they are unset).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <!-- a small datagram takes ~1 KB of a socket buffer: the kernel default (212 KB) holds ~5 ms of
             an as-fast-as-possible run, a descheduled receive thread loses a burst; 4 MB (the
             usual net.core.rmem_max; Fast DDS falls back to what the kernel allows) holds ~100 ms -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>loopback_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="flexarm_loopback" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>loopback_udp</transport_id>
          <transport_id>loopback_shm</transport_id>
        </userTransports>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4><address>127.0.0.1</address></udpv4>
          </locator>
        </defaultUnicastLocatorList>
        <builtin>
          <!-- unicast-only discovery: a participant that misses another's initial announcements finds it at
               the next periodic one (default 3 s; start-ups were seen 12 s late): announce fast for 3 s,
               then every second -->
          <discovery_config>
            <initialAnnouncements>
              <count>30</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <leaseDuration><sec>10</sec></leaseDuration>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4><address>127.0.0.1</address></udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4><address>127.0.0.1</address></udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
