<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for participants in containers that share no /dev/shm (no `ipc: host`): UDP
  only, and no data sharing (which hands fixed-size samples over shared memory between processes
  Fast DDS takes to be on one host, and then finds no segment to open).
    narrate's participants:  FASTRTPS_DEFAULT_PROFILES_FILE=/path/to/fastdds_udp.xml
    ROS 2 nodes (rmw_fastrtps_cpp): the same, and RMW_FASTRTPS_USE_QOS_FROM_XML=1
  docker/compose.yaml uses it.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp_only</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="narrate_udp_only" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>udp_only</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <data_writer profile_name="narrate_no_data_sharing_writer" is_default_profile="true">
      <qos>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="narrate_no_data_sharing_reader" is_default_profile="true">
      <qos>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
    </data_reader>
  </profiles>
</dds>
