<?xml version="1.0" encoding="UTF-8"?>
<!-- For Fast DDS tools and third-party programs on a mission network (Speleo's own processes take the same
     setting from the mission: dds.discovery.server): makes the default participant a client of the mission's
     discovery server.  FASTRTPS_DEFAULT_PROFILES_FILE=/etc/speleo/discovery_client.xml <program> -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="speleo_discovery_client" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>10.77.0.1</address>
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
</dds>
