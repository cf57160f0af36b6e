#!/usr/bin/env python3
"""Talk to appeal's robot server over zenoh with tools appeal did not write.

eclipse-zenoh (the Python binding, pinned to the Rust crate's version) connects to ENDPOINT as a
peer with multicast scouting off, as a ROS 2 tool behind zenoh-bridge-ros2dds would see the robot.
rosbags (an independent ROS 2 CDR implementation, Jazzy store) then:

  (a) decodes the first scan, odom, clock, tf and map appeal publishes, and re-encodes each to
      the same bytes;
  (b) encodes a geometry_msgs/Twist and a geometry_msgs/PoseStamped, which are published on
      cmd_vel and goal_pose (several times, so a late subscriber still gets one).

Usage: zenoh_ros_robot.py ENDPOINT NAMESPACE. Prints one JSON object on stdout: per topic the
decoded summary, whether the re-encoding was byte-equal, and the hex of what it sent.
"""

import json
import sys
import threading
import time

import zenoh
from rosbags.typesys import Stores, get_typestore

TOPICS = {
    'scan': 'sensor_msgs/msg/LaserScan',
    'odom': 'nav_msgs/msg/Odometry',
    'clock': 'rosgraph_msgs/msg/Clock',
    'tf': 'tf2_msgs/msg/TFMessage',
    'map': 'nav_msgs/msg/OccupancyGrid',
}


def summary(topic, msg):
    if topic == 'scan':
        return {'frame_id': msg.header.frame_id, 'n': len(msg.ranges),
                'angle_min': float(msg.angle_min), 'range_max': float(msg.range_max),
                'stamp': msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9}
    if topic == 'odom':
        p = msg.pose.pose.position
        return {'frame_id': msg.header.frame_id, 'child_frame_id': msg.child_frame_id,
                'x': p.x, 'y': p.y, 'qz': msg.pose.pose.orientation.z,
                'qw': msg.pose.pose.orientation.w}
    if topic == 'clock':
        return {'t': msg.clock.sec + msg.clock.nanosec * 1e-9}
    if topic == 'tf':
        return {'frames': [[t.header.frame_id, t.child_frame_id] for t in msg.transforms]}
    if topic == 'map':
        return {'width': msg.info.width, 'height': msg.info.height,
                'resolution': float(msg.info.resolution), 'frame_id': msg.header.frame_id,
                'cells': len(msg.data)}
    raise KeyError(topic)


def main():
    endpoint, namespace = sys.argv[1], sys.argv[2]
    prefix = f'{namespace}/' if namespace else ''
    ts = get_typestore(Stores.ROS2_JAZZY)
    conf = zenoh.Config()
    conf.insert_json5('mode', '"peer"')
    conf.insert_json5('connect/endpoints', json.dumps([endpoint]))
    conf.insert_json5('listen/endpoints', '[]')
    conf.insert_json5('scouting/multicast/enabled', 'false')
    got = {}
    lock = threading.Lock()
    done = threading.Event()

    def on_sample(topic):
        def handle(sample):
            raw = bytes(sample.payload.to_bytes())
            with lock:
                if topic in got:
                    return
                try:
                    msg = ts.deserialize_cdr(raw, TOPICS[topic])
                    again = bytes(ts.serialize_cdr(msg, TOPICS[topic]))
                    got[topic] = {'type': TOPICS[topic], 'bytes_equal': again == raw,
                                  'len': len(raw), 'value': summary(topic, msg)}
                except Exception as e:  # reported, not raised: the test names the topic
                    got[topic] = {'type': TOPICS[topic], 'error': repr(e)}
                if len(got) == len(TOPICS):
                    done.set()
        return handle

    Twist = ts.types['geometry_msgs/msg/Twist']
    Vector3 = ts.types['geometry_msgs/msg/Vector3']
    PoseStamped = ts.types['geometry_msgs/msg/PoseStamped']
    Header = ts.types['std_msgs/msg/Header']
    Time = ts.types['builtin_interfaces/msg/Time']
    Pose = ts.types['geometry_msgs/msg/Pose']
    Point = ts.types['geometry_msgs/msg/Point']
    Quaternion = ts.types['geometry_msgs/msg/Quaternion']
    twist = Twist(linear=Vector3(x=0.25, y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=-0.5))
    goal = PoseStamped(
        header=Header(stamp=Time(sec=3, nanosec=500), frame_id='map'),
        pose=Pose(position=Point(x=1.5, y=2.25, z=0.0),
                  orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)))
    twist_bytes = bytes(ts.serialize_cdr(twist, 'geometry_msgs/msg/Twist'))
    goal_bytes = bytes(ts.serialize_cdr(goal, 'geometry_msgs/msg/PoseStamped'))

    with zenoh.open(conf) as session:
        subs = [session.declare_subscriber(prefix + t, on_sample(t)) for t in TOPICS]
        received = done.wait(15.0)
        cmd = session.declare_publisher(prefix + 'cmd_vel')
        goal_pub = session.declare_publisher(prefix + 'goal_pose')
        for _ in range(10):
            cmd.put(twist_bytes)
            goal_pub.put(goal_bytes)
            time.sleep(0.05)
        del subs
    with lock:
        print(json.dumps({'received_all': received, 'topics': got,
                          'sent': {'cmd_vel': twist_bytes.hex(), 'goal_pose': goal_bytes.hex()}}))


if __name__ == '__main__':
    main()
