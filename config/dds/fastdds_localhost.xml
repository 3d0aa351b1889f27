<?xml version="1.0" encoding="UTF-8" ?>
<!--
  crazyflie_sil default Fast DDS profile: DDS stays on this machine.
  The builtin transports are switched off; participants use shared memory plus UDPv4
  restricted to 127.0.0.1, so every socket binds to loopback and no discovery traffic
  (multicast included) goes to another interface. design.md §7.
  Users who want other machines pass `crazyflie-sil fly --dds system` or their own profile.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>cf_sil_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>cf_sil_udp_loopback</transport_id>
        <type>UDPv4</type>
        <!-- unicast discovery probes this many participant ports per peer: the default (4)
             leaves the 5th and later participants of a host undiscovered -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="cf_sil_localhost" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>cf_sil_shm</transport_id>
          <transport_id>cf_sil_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
