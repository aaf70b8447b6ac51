rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    auv_attitude.complete: 'true'
    auv_attitude.import.info: BROAD trial 02_undisturbed_slow_rotation_B
    auv_attitude.import.source: 02_undisturbed_slow_rotation_B.hdf5
    auv_attitude.import.truth_skipped: '0'
    auv_attitude.reason: ''
  duration:
    nanoseconds: 29998500000
  files:
  - duration:
      nanoseconds: 29998500000
    message_count: 17146
    path: broad_02_excerpt.mcap
    starting_time:
      nanoseconds_since_epoch: 32000500000
  message_count: 17146
  relative_file_paths:
  - broad_02_excerpt.mcap
  ros_distro: jazzy
  starting_time:
    nanoseconds_since_epoch: 32000500000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 8572
    topic_metadata:
      name: /imu/data_raw
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 8572
    topic_metadata:
      name: /ground_truth/pose
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 2
    topic_metadata:
      name: /ground_truth/movement
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Header
      type_description_hash: 
        RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01
  version: 9
