# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The simulated launch graph: launch_sim, one estimator per method, the evaluator.

``launch_sim``, one ``attitude_estimator`` per method in the namespace ``/<method>``, and
``attitude_evaluator`` scoring them against the truth:
``ros2 launch auv_attitude sim_graph.launch.py methods:=weighted,improved seed:=3
report_dir:=/tmp/report``.  launch_sim waits until every estimator and the evaluator have
subscribed, then publishes the launch at ``real_time_factor`` (1 = real time); the evaluator
writes its report after the end marker.  ``auv-attitude run`` starts the same graph with a
recorder and waits on the graph itself.

The estimators start at the launcher attitude (``init_mode: launcher``: launch_sim's tube, the
node's default being a robot's ``accel_window``).  Their ``/tf``, one per method, goes
``imu_link -> <method>/odom`` (``reverse_tf``): every estimator has the same IMU frame, which
can have one parent only, so each method's world hangs below it.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from auv_attitude.core.estimation.estimators import METHODS
from auv_attitude.ros import graph
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

CONFIG = Path(get_package_share_directory('auv_attitude')) / 'config'


def _nodes(context):
    methods = [m.strip() for m in LaunchConfiguration('methods').perform(context).split(',')
               if m.strip()]
    nodes = [Node(package='auv_attitude', executable='attitude_estimator',
                  name='attitude_estimator', namespace=m,
                  # on launch_sim's /clock, so the stamp-delay check reads sim time; the
                  # launcher start; /tf imu_link -> <m>/odom, so the methods do not give
                  # imu_link one parent each
                  parameters=[LaunchConfiguration('estimator_params_file'), {
                      'method': m, 'use_sim_time': True, 'init_mode': 'launcher',
                      'fixed_frame': f'{m}/odom', 'reverse_tf': True}],
                  remappings=[(graph.ESTIMATOR_INPUT.name, graph.ESTIMATOR_INPUT.absolute())],
                  output='screen') for m in methods]
    nodes.append(Node(
        package='auv_attitude', executable='attitude_evaluator', name='attitude_evaluator',
        parameters=[str(CONFIG / 'attitude_evaluator.yaml'), {
            'estimate_topics': [graph.ESTIMATE_IMU.absolute(m) for m in methods],
            'names': methods, 'report_dir': LaunchConfiguration('report_dir')}],
        output='screen'))
    nodes.append(Node(
        package='auv_attitude', executable='launch_sim', name='launch_sim',
        parameters=[LaunchConfiguration('sim_params_file'), {
            'seed': LaunchConfiguration('seed'),
            'real_time_factor': LaunchConfiguration('real_time_factor'),
            'wait_for_subscribers': len(methods),
            'wait_for': [f'{graph.TRUTH_POSE.name}=1']}],  # the evaluator (no recorder)
        output='screen'))
    return nodes


def generate_launch_description():
    """Return the simulated graph with its launch arguments."""
    return LaunchDescription([
        DeclareLaunchArgument('methods', default_value=','.join(METHODS),
                              description='comma-separated estimator methods'),
        DeclareLaunchArgument('seed', default_value='0', description='sensor-error seed'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0',
                              description='stamp seconds per wall second (0: fast)'),
        DeclareLaunchArgument('report_dir', default_value='',
                              description="evaluator report folder ('' = log only)"),
        DeclareLaunchArgument('sim_params_file', default_value=str(CONFIG / 'launch_sim.yaml'),
                              description='launch_sim parameter file'),
        DeclareLaunchArgument('estimator_params_file',
                              default_value=str(CONFIG / 'attitude_estimator.yaml'),
                              description='attitude_estimator parameter file'),
        OpaqueFunction(function=_nodes),
    ])
