"""The rmw_zenoh side of the test robots (ugv_robot.py, real_robot.py): a Zenoh router standing
in for rmw_zenohd, and a ROS 2 node on it with the liveliness tokens, keys and attachments
rmw_zenoh uses (docs/ros2.md), every type and hash from rosbags' own ROS 2 Jazzy type store."""
import json
import math
import struct
import time

import numpy as np
import zenoh
from rosbags.typesys import Stores, get_typestore

store = get_typestore(Stores.ROS2_JAZZY)
T = store.types
TWIST, ODOM, CLOCK = "geometry_msgs/msg/Twist", "nav_msgs/msg/Odometry", "rosgraph_msgs/msg/Clock"
QOS = "2:2:,:,:,:,,"
GID = bytes(range(16))


def dds(name):
    pkg, _, n = name.split("/")
    return f"{pkg}::msg::dds_::{n}_"


class Node:
    """A router on 127.0.0.1:`port` and the node `name` on it, publishing /tether/ugv/odom and
    subscribing /tether/ugv/cmd_vel on `domain`."""

    def __init__(self, port, domain, name):
        conf = zenoh.Config()
        conf.insert_json5("mode", '"router"')
        conf.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
        conf.insert_json5("scouting/multicast/enabled", "false")
        self.session = zenoh.open(conf)
        self.domain = domain
        zid = str(self.session.info.zid())
        lv = self.session.liveliness()
        node = f"@ros2_lv/{domain}/{zid}/0"
        self.tokens = [
            lv.declare_token(f"{node}/0/NN/%/%/{name}"),
            lv.declare_token(f"{node}/1/MP/%/%/{name}/%tether%ugv%odom/{dds(ODOM)}/{store.hash_rihs01(ODOM)}/{QOS}"),
            lv.declare_token(f"{node}/2/MS/%/%/{name}/%tether%ugv%cmd_vel/{dds(TWIST)}/{store.hash_rihs01(TWIST)}/{QOS}"),
        ]
        self.seqs = {}

    def key(self, topic, ty):
        return f"{self.domain}/{topic}/{dds(ty)}/{store.hash_rihs01(ty)}"

    def publisher(self, topic, ty):
        return self.session.declare_publisher(self.key(topic, ty))

    def subscribe(self, topic, callback):
        return self.session.declare_subscriber(f"{self.domain}/{topic}/**", callback)

    def put(self, pub, payload):
        """A sample with rmw_zenoh's 33-byte attachment: sequence number, source time, GID."""
        n = self.seqs.get(id(pub), 0) + 1
        self.seqs[id(pub)] = n
        pub.put(payload, attachment=struct.pack("<qqB", n, time.time_ns(), 16) + GID)


def odometry(sec, nanosec, frame, pose, twist):
    """nav_msgs/msg/Odometry stamped (sec, nanosec) in `frame`: the planar pose (x, y, yaw) and
    twist (v forward, w counter-clockwise), zero covariances, as CDR bytes."""
    x, y, th = pose
    h = math.sin(th / 2.0), math.cos(th / 2.0)
    M = T
    msg = M[ODOM](
        header=M["std_msgs/msg/Header"](stamp=M["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame),
        child_frame_id="base_link",
        pose=M["geometry_msgs/msg/PoseWithCovariance"](
            pose=M["geometry_msgs/msg/Pose"](
                position=M["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                orientation=M["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=h[0], w=h[1])),
            covariance=np.zeros(36, dtype=np.float64)),
        twist=M["geometry_msgs/msg/TwistWithCovariance"](
            twist=M[TWIST](linear=M["geometry_msgs/msg/Vector3"](x=twist[0], y=0.0, z=0.0),
                           angular=M["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=twist[1])),
            covariance=np.zeros(36, dtype=np.float64)))
    return bytes(store.serialize_cdr(msg, ODOM))


def hash_ok(key, ty):
    """Whether a sample's key carries rosbags' RIHS01 hash of `ty`."""
    return key.split("/")[-1] == store.hash_rihs01(ty)
