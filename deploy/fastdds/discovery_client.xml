<?xml version="1.0" encoding="UTF-8" ?>
<!--
  APO stages on several hosts: every participant is a CLIENT of the Fast DDS discovery server
  that apo-discovery.service runs (fast-discovery-server -i 0, GUID prefix 44.53.00.5f...).
  Discovery goes by unicast to that server only: no multicast. Data flows directly between the
  stages: over shared memory on the same host, over UDPv4 unicast between hosts.

  Before use, on every host:
    1. Replace 127.0.0.1 in <address> below by the address of the host that runs
       apo-discovery.service (its APO_DISCOVERY_ADDRESS in apo.env; 127.0.0.1 serves only the
       server's own host), and 11811 by its APO_DISCOVERY_PORT if you changed that.
    2. Set APO_FASTDDS_PROFILE to this file in apo.env (or pass it with --profile).
  More servers: add a <RemoteServer> each (prefix 44.53.<id in hex>.5f.45.50.52.4f.53.49.4d.41
  for `fast-discovery-server -i <id>`).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>shm</transport_id>
      <type>SHM</type>
      <!-- At least twice the largest sample (range images). -->
      <segment_size>8388608</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="discovery_client" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports>
        <transport_id>shm</transport_id>
        <transport_id>udp</transport_id>
      </userTransports>
      <builtin>
        <discovery_config>
          <discoveryProtocol>CLIENT</discoveryProtocol>
          <discoveryServersList>
            <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
              <metatrafficUnicastLocatorList>
                <locator>
                  <udpv4>
                    <address>127.0.0.1</address>
                    <port>11811</port>
                  </udpv4>
                </locator>
              </metatrafficUnicastLocatorList>
            </RemoteServer>
          </discoveryServersList>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
