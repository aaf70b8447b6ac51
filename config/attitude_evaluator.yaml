# Parameters of the attitude_evaluator node (auv_attitude/nodes/attitude_evaluator.py,
# EvaluatorParams plus the string arrays estimate_topics and names).  Every parameter is here
# with its default (test/test_attitude_evaluator_node.py checks them against the code).
# Use: ros2 run auv_attitude attitude_evaluator \
#        --ros-args --params-file config/attitude_evaluator.yaml
# Keyed /**: it applies to the node in any namespace (a key attitude_evaluator: would apply
# only to a node of that name at the root, and be ignored in /weighted or /nav).
/**:
  ros__parameters:
    estimate_topics: [imu/data]   # '', estimate topics, one stream each
    # names: [weighted]           # '', stream names, one per topic; default (unset, as an
                                  # empty list cannot be written here): from the topic,
                                  # /weighted/imu/data -> weighted
    estimate_type: imu            # '', imu (sensor_msgs/Imu) | pose (geometry_msgs/PoseStamped)
    truth_topic: ground_truth/pose  # '', geometry_msgs/PoseStamped, ENU world / FLU body
    finished_topic: launch_sim/finished  # '', std_msgs/Header end marker, frame_id samples=N
    match_tolerance: 0.0          # s, truth interpolated (slerp) within this; 0 = exact stamps
    time_origin: first_truth      # '', origin of times and phases: first_truth | zero
    report_dir: ''                # '', folder of report.json, report.md, PNGs; '' = no files
    overwrite: false              # '', replace a report.json already in report_dir
    plots: true                   # '', write the PNG plots with the report
    rms_period: 1.0               # s, period of evaluation/<name>/rms and /diagnostics
    drain_timeout: 2.0            # s, after the end marker: report when quiet this long
    exit_after_report: false      # '', end the process once the report is written
