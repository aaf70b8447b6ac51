# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
One ``attitude_estimator`` on a robot stack.

``ros2 launch auv_attitude attitude_estimator.launch.py input:=/my_imu/data_raw
namespace:=nav method:=improved params_file:=/path/to/my.yaml``: the input topic is remapped,
the outputs (``imu/data``, ``attitude/*``) are in the namespace, the parameter file is the
shipped one unless given, and ``method`` overrides the file's.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from auv_attitude.core.estimation.estimators import METHODS
from auv_attitude.ros import graph
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """Return the estimator with its launch arguments."""
    config = Path(get_package_share_directory('auv_attitude')) / 'config'
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the node and its outputs'),
        DeclareLaunchArgument('input', default_value=graph.ESTIMATOR_INPUT.name,
                              description='the raw IMU topic (sensor_msgs/Imu) to read'),
        DeclareLaunchArgument('params_file',
                              default_value=str(config / 'attitude_estimator.yaml'),
                              description='attitude_estimator parameter file'),
        DeclareLaunchArgument('method', default_value='weighted',
                              description='the estimator: ' + ', '.join(METHODS)),
        Node(package='auv_attitude', executable='attitude_estimator',
             name='attitude_estimator', namespace=LaunchConfiguration('namespace'),
             parameters=[LaunchConfiguration('params_file'),
                         {'method': LaunchConfiguration('method')}],
             remappings=[(graph.ESTIMATOR_INPUT.name, LaunchConfiguration('input'))],
             output='screen'),
    ])
