<?xml version="1.0" encoding="UTF-8"?>
<!--
  motor_drive's default Fast DDS profile (motor_drive/nodes/dds.py): user data over UDP on
  loopback, not over shared memory. A node that stops reading for more than 1 s (SIGSTOP,
  a debugger, a starved process) gets its shared-memory port declared dead and regenerated
  by its writers' processes (Fast DDS 3.2 SharedMemGlobal::Port::WatchTask,
  healthy_check_timeout_ms = 1000, fixed by rmw_fastrtps for ROS_AUTOMATIC_DISCOVERY_RANGE=
  LOCALHOST); a paused estimator never received again (most likely a race in that
  regeneration).
  Announcing only a UDP loopback locator for user data keeps writers off that port.
  Discovery is unchanged. Replace it with your own FASTDDS_DEFAULT_PROFILES_FILE if you need
  to; keep this locator list in it.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="motor_drive_user_data_over_udp" is_default_profile="true">
      <rtps>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
