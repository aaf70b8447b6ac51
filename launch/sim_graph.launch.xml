<!--
  Copyright 2026 The auv_attitude authors
  SPDX-License-Identifier: Apache-2.0

  The simulated launch graph for one method, as sim_graph.launch.py (which takes a list):
  ros2 launch auv_attitude sim_graph.launch.xml method:=improved seed:=3
  The estimator starts at the launcher attitude (init_mode launcher); its /tf goes
  imu_link -> <method>/odom (reverse_tf), as the Python file's.
-->
<launch>
  <arg name="method" default="weighted" description="accel, gyro, complementary, weighted or improved"/>
  <arg name="seed" default="0" description="sensor-error seed"/>
  <arg name="real_time_factor" default="1.0" description="stamp seconds per wall second (0: fast)"/>
  <arg name="report_dir" default="" description="evaluator report folder ('' = log only)"/>
  <node pkg="auv_attitude" exec="attitude_estimator" name="attitude_estimator"
        namespace="$(var method)" output="screen">
    <param from="$(find-pkg-share auv_attitude)/config/attitude_estimator.yaml"/>
    <param name="method" value="$(var method)"/>
    <param name="use_sim_time" value="true"/>
    <param name="init_mode" value="launcher"/>
    <param name="fixed_frame" value="$(var method)/odom"/>
    <param name="reverse_tf" value="true"/>
    <remap from="imu/data_raw" to="/imu/data_raw"/>
  </node>
  <node pkg="auv_attitude" exec="attitude_evaluator" name="attitude_evaluator" output="screen">
    <param from="$(find-pkg-share auv_attitude)/config/attitude_evaluator.yaml"/>
    <param name="estimate_topics" value="['/$(var method)/imu/data']"/>
    <param name="names" value="['$(var method)']"/>
    <param name="report_dir" value="$(var report_dir)"/>
  </node>
  <node pkg="auv_attitude" exec="launch_sim" name="launch_sim" output="screen">
    <param from="$(find-pkg-share auv_attitude)/config/launch_sim.yaml"/>
    <param name="seed" value="$(var seed)"/>
    <param name="real_time_factor" value="$(var real_time_factor)"/>
    <param name="wait_for_subscribers" value="1"/>
    <param name="wait_for" value="['ground_truth/pose=1']"/>
  </node>
</launch>
