"""A kinematic UGV outside tether, for `tether run --mode realtime --ugv external`.

It plays rmw_zenohd's part (a Zenoh router listening where --ros2-connect points) and a robot
node on it, as a simulator on use_sim_time would: on every /clock tick it integrates the latest
/tether/ugv/cmd_vel (a unicycle, exactly) over the time since the last tick and answers with
nav_msgs/msg/Odometry on /tether/ugv/odom stamped with that tick, in frame `map`. A repeated
tick is answered with the same odometry. Messages are decoded and encoded by `rosbags` (its own
ROS 2 Jazzy type store), keys carry rosbags' RIHS01 hashes, samples the 33-byte attachment.

usage: python3 ugv_robot.py PORT DOMAIN X Y HEADING SPEED TURN_RATE [FAULT]
  FAULT: silent@T (no answer from mission time T on), teleport@T (jumps 5 m at T),
         fast@K (drives K times the commanded speed)
Prints "ready" once listening, and one JSON report after the mission's end.
"""
import json
import math
import sys
import threading
import time

import rmw_node

port, domain = sys.argv[1], sys.argv[2]
x, y, th = (float(v) for v in sys.argv[3:6])
speed, turn_rate = float(sys.argv[6]), float(sys.argv[7])
fault = sys.argv[8] if len(sys.argv) > 8 else ""
fault_kind, _, fault_arg = fault.partition("@")

node = rmw_node.Node(port, domain, "kinematic_ugv")
store, T = rmw_node.store, rmw_node.T
TWIST, ODOM, CLOCK = rmw_node.TWIST, rmw_node.ODOM, rmw_node.CLOCK
pub = node.publisher("tether/ugv/odom", ODOM)
session = node.session

lock = threading.Lock()
ended = threading.Event()
state = {"t": None, "v": 0.0, "w": 0.0, "seq": 0, "stamp": None, "teleported": False}
report = {"twists": 0, "late_twists": 0, "clocks": 0, "odometry": 0, "repeats": 0, "over_limit": 0,
          "bad_hash": [], "bad_attachment": 0, "undecodable": [], "poses": {}}


def check_key(k, ty):
    if not rmw_node.hash_ok(k, ty) and ty not in report["bad_hash"]:
        report["bad_hash"].append(ty)


def odometry(sec, nanosec):
    return rmw_node.odometry(sec, nanosec, "map", (x, y, th), (state["v"], state["w"]))


def publish(payload):
    node.put(pub, payload)
    report["odometry"] += 1


def integrate(dt):
    global x, y, th
    v = state["v"] * (float(fault_arg) if fault_kind == "fast" else 1.0)
    w = state["w"]
    # The chord of the arc, along its mean heading: exact, and stable as w goes to 0.
    half = w * dt / 2.0
    chord = v * dt if abs(half) < 1e-9 else 2.0 * v * math.sin(half) / w
    x += chord * math.cos(th + half)
    y += chord * math.sin(th + half)
    th = math.atan2(math.sin(th + w * dt), math.cos(th + w * dt))


def on_twist(s):
    att = s.attachment.to_bytes() if s.attachment is not None else b""
    with lock:
        check_key(str(s.key_expr), TWIST)
        if len(att) != 33 or att[16] != 16:
            report["bad_attachment"] += 1
        try:
            m = store.deserialize_cdr(s.payload.to_bytes(), TWIST)
        except Exception as e:  # noqa: BLE001 - any failure to decode is the finding
            report["undecodable"].append(("cmd_vel", str(e)))
            return
        report["twists"] += 1
        if abs(m.linear.x) > speed * (1 + 1e-9) or abs(m.angular.z) > turn_rate * (1 + 1e-9):
            report["over_limit"] += 1
        state["v"], state["w"] = m.linear.x, m.angular.z
        state["tseq"] = int.from_bytes(att[:8], "little", signed=True) if len(att) == 33 else -1


def on_clock(s):
    global x
    with lock:
        check_key(str(s.key_expr), CLOCK)
        m = store.deserialize_cdr(s.payload.to_bytes(), CLOCK)
        report["clocks"] += 1
        sec, ns = m.clock.sec, m.clock.nanosec
        t = sec + ns * 1e-9
        if fault_kind == "silent" and t >= float(fault_arg):
            return
        if state["t"] is not None and (sec, ns) == state["stamp"]:
            report["repeats"] += 1
        elif state["t"] is None or t > state["t"]:
            if state["t"] is not None:
                integrate(t - state["t"])
            if fault_kind == "teleport" and t >= float(fault_arg) and not state["teleported"]:
                state["teleported"] = True
                x += 5.0
            state["t"], state["stamp"] = t, (sec, ns)
            report["poses"][str(sec * 1_000_000_000 + ns)] = [x, y, th]
            # The twist for the tick that just ended is the k-th one sent (k distinct ticks in).
            k = len(report["poses"]) - 1
            if k > 0 and state.get("tseq") != k:
                report["late_twists"] += 1
        else:
            return
        publish(odometry(sec, ns))


def on_event(s):
    if b'"kind":"mission_end"' in s.payload.to_bytes():
        ended.set()


subs = [
    node.subscribe("tether/ugv/cmd_vel", on_twist),
    node.subscribe("clock", on_clock),
    node.subscribe("tether/events", on_event),
]
print("ready", flush=True)
ended.wait(timeout=120)
time.sleep(0.3)
with lock:
    print(json.dumps(report), flush=True)
session.close()
