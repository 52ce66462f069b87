<?xml version="1.0" encoding="UTF-8"?>
<!-- The mission's Fast DDS discovery server (speleo-discovery.service runs it):
       fast-discovery-server -x /etc/speleo/discovery_server.xml
     Server id 0: GUID prefix 44.53.00.5f.45.50.52.4f.53.49.4d.41, the prefix Fast DDS derives from id 0, which
     is what a Speleo participant with dds.discovery: {server: "ADDR:PORT", server_id: 0} expects. Put the
     surface host's address (the one every robot can reach) in <address>; keep the port in step with the
     mission's dds.discovery.server. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="speleo_discovery_server" is_default_profile="true">
      <rtps>
        <name>speleo-discovery-server</name>
        <prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <!-- The server's own lease: its clients drop it after 20 s without a word from it (Fast DDS's
                 default). How long the server keeps a client is that client's lease (dds.lease_duration_s,
                 3 s unless the mission says; above the longest link outage a mission expects). -->
            <leaseDuration><sec>20</sec></leaseDuration>
            <leaseAnnouncement><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>10.77.0.1</address>
                <port>11811</port>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
