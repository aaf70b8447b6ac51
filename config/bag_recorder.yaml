# Parameters of the bag_recorder node (auv_attitude/nodes/bag_recorder.py, RecorderParams).
# Every parameter is here with its default; all are read-only.
# Use: ros2 run auv_attitude bag_recorder --ros-args --params-file config/bag_recorder.yaml \
#        -p output:=runs/my_launch
# Relative topic names resolve in the node's namespace (and follow remaps).
# Keyed /**: it applies to the node in any namespace (a key bag_recorder: would apply
# only to a node of that name at the root, and be ignored in /weighted or /nav).
/**:
  ros__parameters:
    output: ''                  # '', bag directory to write (required); <output>.partial until closed
    overwrite: false            # '', replace an existing bag at output (else refused)
    storage: mcap               # '', mcap (Jazzy default) | sqlite3
    # 'name:pkg/msg/Type' subscribes at start (nothing published after the start line is
    # missed); 'name' alone waits until the graph shows the topic's type.
    topics:
      - imu/data_raw:sensor_msgs/msg/Imu
      - imu/data_true:sensor_msgs/msg/Imu
      - ground_truth/pose:geometry_msgs/msg/PoseStamped
      - /clock:rosgraph_msgs/msg/Clock
      - imu/mag:sensor_msgs/msg/MagneticField
      - launch_sim/finished:std_msgs/msg/Header
    all_topics: false           # '', also record every topic discovered (ros2 bag record -a)
    discovery_period: 0.5       # s, graph polls: topics to discover, publishers to check
    # End marker: std_msgs/Header with frame_id 'samples=N' (launch_sim, bag_player).  The bag
    # is complete only if it came and every expected_from_marker topic holds exactly N
    # messages.  '' : no marker needed.
    marker_topic: launch_sim/finished
    expected_from_marker:
      - imu/data_raw
      - imu/data_true
      - ground_truth/pose
    latched_topics:             # subscribed transient local, so a marker sent earlier arrives
      - launch_sim/finished
    diagnostics_period: 1.0     # s, period of /diagnostics (counts per topic)
    flush_period: 0.5           # s, longest time written messages stay in memory (lost on SIGKILL)
