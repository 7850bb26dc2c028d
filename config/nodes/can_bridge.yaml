# can_bridge: one joint on a CiA 402 drive (ros2 run motor_drive can_bridge --ros-args
# --params-file config/nodes/can_bridge.yaml). Units: s, rad (or m), bit/s.
# The heartbeat times suit the simulated drive on a loaded 2-core machine; on real
# hardware a drive watch of 0.1 s and a drive timeout of 0.3 s are usual.
/**/can_bridge:
  ros__parameters:
    node:
      autostart: false            # true: configure + activate at start
      publish_clock: false        # true: /clock = bus time (a simulated, lock-step drive)
      joint_state_every: 1        # joint_states every n bus cycles
      transition_timeout: 30.0    # s for the drive to reach a requested state
      frame_id: base_link
    bridge:
      joint: joint1               # the URDF joint
      unit: rad                   # rad (rotary) or m (linear)
      mode: cyclic_position       # cyclic_position | profile_position | velocity
      answer_timeout: 10.0        # s for the drive to answer a SYNC
    host:
      node_id: 5                  # the drive
      host_id: 1                  # this host (its heartbeat 0x701)
      period: 0.001               # s, SYNC
      counts_per_unit: 0.0        # 0: 40 000 per revolution (rad), 1 per um (m)
      host_heartbeat: 0.05        # s
      drive_watch: 1.0            # s: the drive faults if the host is silent this long
      drive_timeout: 2.0          # s: the drive counts as lost after this long silent
      sdo_timeout: 5.0            # s
      boot_timeout: 60.0          # s: configure waits this long for the drive's boot-up
      eds: ''                     # the drive's EDS file ('': the standard CiA 402 objects)
      wait_for_answer: true       # lock-step SYNC (a simulated drive); false: free-running
    follower:
      deadline: 0.1               # s: older joint_commands stop the axis under control
      max_velocity: 20.0          # rad/s (or m/s): no command makes the target jump
      deceleration: 200.0         # rad/s^2 (or m/s^2) of a controlled stop
    bus:
      interface: slcan            # socketcan on real hardware (channel: can0)
      channel: /tmp/motor_drive_can/host
      bitrate: 1000000
      log: ''                     # BLF file of every frame ('' none)
