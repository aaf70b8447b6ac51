<!--
  Copyright 2026 The auv_attitude authors
  SPDX-License-Identifier: Apache-2.0

  One attitude_estimator on a robot stack, as attitude_estimator.launch.py:
  ros2 launch auv_attitude attitude_estimator.launch.xml input:=/my_imu/data_raw namespace:=nav
-->
<launch>
  <arg name="namespace" default="" description="namespace of the node and its outputs"/>
  <arg name="input" default="imu/data_raw" description="the raw IMU topic (sensor_msgs/Imu) to read"/>
  <arg name="params_file" default="$(find-pkg-share auv_attitude)/config/attitude_estimator.yaml"
       description="attitude_estimator parameter file"/>
  <arg name="method" default="weighted" description="the estimator method (the attitude_estimator node lists them in its parameter description)"/>
  <node pkg="auv_attitude" exec="attitude_estimator" name="attitude_estimator"
        namespace="$(var namespace)" output="screen">
    <param from="$(var params_file)"/>
    <param name="method" value="$(var method)"/>
    <remap from="imu/data_raw" to="$(var input)"/>
  </node>
</launch>
