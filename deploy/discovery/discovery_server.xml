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
            <!-- A client that stops announcing itself for 3 s is dropped (the Speleo participants' lease). -->
            <leaseDuration><sec>3</sec></leaseDuration>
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
