<?xml version="1.0" encoding="UTF-8" ?>
<!--
  speleo_qos.xml: one writer and one reader profile per data class of Speleo's DDS topics.
  Loaded at start with DomainParticipantFactory::load_XML_profiles_file (speleo::qos::load_profiles).
  Topic -> profile table: idl/README.md and idl/include/speleo/idl/topics.hpp.

  What is NOT here, and why:
  - Participants (transport, discovery, lease) are built in C++ from typed options
    (speleo::qos::make_participant_qos): the mission file, not this file, says UDP or shared memory.
  - Flow controllers: the Fast DDS 2.9 XML parser rejects <flow_controller_descriptor_list>, and the
    legacy <throughputController> aborts an asynchronous writer. speleo::qos::use_link_budget() switches a
    writer to ASYNCHRONOUS publishing through the participant's C++ flow controller instead.
  - Writers here publish SYNCHRONOUSLY (lowest latency) unless a link budget is configured.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>

    <!-- ===================================================================================================
         KEYFRAMES (speleo/keyframes): the map itself. Every keyframe matters and a robot or mothership that
         joins late must be able to rebuild the whole map, so:
         - RELIABLE: a lost keyframe is a hole in a peer's map; repair it.
         - TRANSIENT_LOCAL: the writer keeps what it sent and replays it to late-joining readers.
         - KEEP_ALL: keep-last would silently drop old keyframes from that replay.
         - Resource limits, sized on purpose: one writer publishes one instance (its own robot_id), so
           max_instances = 1 and max_samples = max_samples_per_instance = 4096 keyframes, the history a
           late joiner can receive (about 70 min at one keyframe per second; ~4 KB each for K = 100,
           16 MB). When it is full the writer drops the oldest keyframe once every reader acknowledged it,
           and write() blocks up to max_blocking_time (1 s) otherwise, then fails: callers check it.
           Fast DDS refuses a writer unless max_samples >= max_instances * max_samples_per_instance.
         - DYNAMIC_REUSABLE memory: payloads sized to the real sample, not to the 60 KB bound of the type.
         - AUTOMATIC liveliness with a 2 s lease: a killed robot is noticed by its peers within ~2 s.
         ================================================================================================= -->
    <data_writer profile_name="speleo_keyframe_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4096</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>1</sec><nanosec>0</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <!-- Heartbeats every 100 ms: a lost keyframe is repaired within ~0.1 s on a clean link. -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>

    <!-- Reader side of keyframes: must request what the writer offers (RELIABLE, TRANSIENT_LOCAL) or the
         two never match. KEEP_ALL so no received keyframe is overwritten before the listener takes it.
         Limits: up to 32 robots (instances) x 4096 keyframes each; the listener takes samples as they
         arrive, so the history is normally nearly empty. The liveliness lease (2 s) must be >= the
         writer's for the QoS to be compatible. -->
    <data_reader profile_name="speleo_keyframe_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>131072</max_samples>
          <max_instances>32</max_instances>
          <max_samples_per_instance>4096</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

    <!-- ===================================================================================================
         ODOMETRY (speleo/odometry): 10 Hz poses. Only the newest matters; a repaired old pose is worse than
         the next fresh one, and repair traffic would eat the map's link budget, so:
         - BEST_EFFORT, VOLATILE, KEEP_LAST 1.
         - DEADLINE 150 ms, publishing at 10 Hz (every 100 ms on an absolute schedule). A deadline equal to
           the period (100 ms) counts every late wake-up of the publishing thread as a miss: on an exact
           100 ms schedule about every other period was reported missed on this shared 2-core host, and the
           earlier work-around (publishing every 95 ms) only moved the threshold to 5 ms of jitter. 150 ms
           is one period plus half a period of jitter allowance: a miss now means a pose really went
           missing (one sample lost or late by half a period, or a stalled robot), and zero misses in a
           healthy run. on_offered_deadline_missed / on_requested_deadline_missed fire once per 150 ms of
           silence and speleo::qos listeners count them; speleo-robot counts a peer's misses only while
           that peer is alive (robot_agent/peer_monitor.hpp).
         ================================================================================================= -->
    <data_writer profile_name="speleo_odometry_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>150000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
    </data_writer>

    <!-- The reader's deadline must be >= the writer's (150 ms) to match; equal. The 2 s liveliness lease is
         how a robot notices a killed peer (robot_agent/peer_monitor.hpp). -->
    <data_reader profile_name="speleo_odometry_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>150000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>

    <!-- ===================================================================================================
         TRAJECTORIES (speleo/trajectories): the plan a robot flies next; a new plan replaces the old.
         - RELIABLE: a plan is rare and must arrive whole.
         - KEEP_LAST 1: only the current plan matters; TRANSIENT_LOCAL so a late joiner gets it at once.
         - DEADLINE 1 s: planners re-publish at >= 1 Hz; a silent planner is counted as missed deadlines.
         ================================================================================================= -->
    <data_writer profile_name="speleo_trajectory_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <deadline><period><sec>1</sec><nanosec>0</nanosec></period></deadline>
      </qos>
      <!-- Heartbeats every 100 ms while a plan is unacknowledged: a plan lost on a full link is repaired
           within ~0.1 s instead of waiting for the default 3 s heartbeat or the next plan 1 s later (behind
           a tc tbf, trajectory latency reached 1.9 s with the default). -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>

    <data_reader profile_name="speleo_trajectory_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <deadline><period><sec>1</sec><nanosec>0</nanosec></period></deadline>
      </qos>
    </data_reader>

    <!-- ===================================================================================================
         ROBOT STATUS (speleo/robot_status): health and counters, published on change and at 1 Hz.
         RELIABLE + TRANSIENT_LOCAL + KEEP_LAST 1: whoever joins sees each robot's latest status.
         ================================================================================================= -->
    <data_writer profile_name="speleo_status_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>

    <data_reader profile_name="speleo_status_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- ===================================================================================================
         MAP CHANGE SETS (speleo/og_changes, speleo/octomap_changes) and MAP PRODUCTS (speleo/map_products,
         mothership -> relay): the baselines' map updates, and what the relay is offered. They must
         travel under the same guarantees as keyframes (RELIABLE, TRANSIENT_LOCAL, KEEP_ALL) or the
         comparison is unfair. Chunks are bounded (< 60 KB, see speleo.idl) so none is fragmented beyond one
         datagram; 16384 chunks of history per writer (one instance).
         ================================================================================================= -->
    <data_writer profile_name="speleo_map_change_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>16384</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>16384</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>1</sec><nanosec>0</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>

    <data_reader profile_name="speleo_map_change_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>524288</max_samples>
          <max_instances>32</max_instances>
          <max_samples_per_instance>16384</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

  </profiles>
</dds>
