# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ROS boundary layer between the numerical core and the nodes.

Everything a node, the pipeline, the replay or the benchmarks need to talk to the graph, in one
place and importable without importing a node:

* :mod:`~auv_attitude.ros.graph`: topic names and types, the end-marker format (no ROS import);
* :mod:`~auv_attitude.ros.convert`: messages <-> the core's arrays (no ROS import);
* :mod:`~auv_attitude.ros.node_params`: every node's parameter dataclasses (no rclpy);
* :mod:`~auv_attitude.ros.declare`: those dataclasses declared as ROS parameters;
* :mod:`~auv_attitude.ros.frame_ids`: frame ids checked where they enter (tf2's rules);
* :mod:`~auv_attitude.ros.qos`: the QoS profiles, chosen once;
* :mod:`~auv_attitude.ros.queued`: taking what is queued on a subscription, in batches;
* :mod:`~auv_attitude.ros.waits`: waiting for a publisher's subscribers to match;
* :mod:`~auv_attitude.ros.pacing`: the paced publisher of the sources;
* :mod:`~auv_attitude.ros.estimates`: the estimator's output messages of one estimate;
* :mod:`~auv_attitude.ros.recording`: a bag's IMU stream and truth, read and checked;
* :mod:`~auv_attitude.ros.probe`: waiting from outside until nodes appear in the graph;
* :mod:`~auv_attitude.ros.entry`: the Jazzy ``main`` pattern of every node.

The nodes (:mod:`auv_attitude.nodes`) are thin Node subclasses over these; nothing here imports
a node.
"""
