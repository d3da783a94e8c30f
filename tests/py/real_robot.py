"""A UGV that behaves like a real one, for `tether run --mode realtime --ugv external`.

It plays rmw_zenohd's part (a Zenoh router listening where --ros2-connect points) and a robot
node on it. Its body is not the kinematic unicycle of ugv_robot.py: the speed and turn rate it
drives follow the commanded twist through a first-order lag, at most an acceleration limit,
and every pose it publishes carries noise. Three kinds of robot, as ROS 2 users have them:

  cooperative  answers every /clock tick of tether's with odometry stamped that tick, frame map
  driver       a robot base driver: ignores /clock, publishes odometry at --rate Hz stamped with
               the wall clock (ROS time = UNIX time), in frame `odom` from its own origin
  gazebo       a simulator and the time master: publishes /clock every millisecond of wall time
               (sim time advancing --rtf times as fast, from --t0), odometry at --rate Hz of sim
               time stamped with it, frame map

usage: python3 real_robot.py PORT DOMAIN KIND [options]   (see --help)
Prints "ready" once listening, and one JSON report after the mission's end.
"""
import argparse
import json
import math
import random
import threading
import time

import rmw_node

ap = argparse.ArgumentParser()
ap.add_argument("port")
ap.add_argument("domain")
ap.add_argument("kind", choices=["cooperative", "driver", "gazebo"])
ap.add_argument("--x", type=float, default=25.0)
ap.add_argument("--y", type=float, default=25.0)
ap.add_argument("--heading", type=float, default=0.0)
ap.add_argument("--lag", type=float, default=0.0, help="s, first-order lag of v and w")
ap.add_argument("--accel", type=float, default=0.0, help="m/s^2, 0: none")
ap.add_argument("--noise", type=float, default=0.0, help="m, a published pose strays at most this")
ap.add_argument("--rate", type=float, default=50.0, help="Hz of odometry (driver, gazebo)")
ap.add_argument("--rtf", type=float, default=1.0, help="gazebo: sim time per wall time")
ap.add_argument("--t0", type=float, default=1000.0, help="gazebo: sim time at start (s)")
ap.add_argument("--odom-origin", default="3.0,-7.0,1.0", help="driver: x,y,yaw of its odom frame start")
ap.add_argument("--stall", type=float, default=None,
                help="s of its own clock after its first motion: from then on it stops (still publishing)")
ap.add_argument("--seed", type=int, default=7)
ap.add_argument("--timeout", type=float, default=240.0)
a = ap.parse_args()
rng = random.Random(a.seed)

node = rmw_node.Node(a.port, a.domain, "real_ugv")
store, T = rmw_node.store, rmw_node.T
TWIST, ODOM, CLOCK = rmw_node.TWIST, rmw_node.ODOM, rmw_node.CLOCK
odom_pub = node.publisher("tether/ugv/odom", ODOM)
clock_pub = node.publisher("clock", CLOCK) if a.kind == "gazebo" else None


class Body:
    """The robot's true state, integrated in small steps."""

    def __init__(self):
        self.x, self.y, self.th = a.x, a.y, a.heading
        self.v = self.w = 0.0          # what it drives
        self.cv = self.cw = 0.0        # what it was told
        self.t = None                  # its own clock at the last integration
        self.moving_since = None
        self.driven = 0.0

    def command(self, v, w):
        self.cv, self.cw = v, w

    def stalled(self, now):
        return a.stall is not None and self.moving_since is not None and now - self.moving_since >= a.stall

    def advance(self, now):
        if self.t is None:
            self.t = now
            return
        while self.t < now - 1e-12:
            h = min(0.002, now - self.t)
            cv, cw = (0.0, 0.0) if self.stalled(self.t) else (self.cv, self.cw)
            if self.moving_since is None and abs(cv) > 0:
                self.moving_since = self.t
            k = 1.0 if a.lag <= 0 else min(1.0, h / a.lag)
            dv = (cv - self.v) * k
            if a.accel > 0:
                dv = max(-a.accel * h, min(a.accel * h, dv))
            self.v += dv
            self.w += (cw - self.w) * k
            if self.stalled(self.t):
                self.v = self.w = 0.0
            self.x += self.v * h * math.cos(self.th + self.w * h / 2)
            self.y += self.v * h * math.sin(self.th + self.w * h / 2)
            self.th = math.atan2(math.sin(self.th + self.w * h), math.cos(self.th + self.w * h))
            self.driven += abs(self.v) * h
            self.t += h

    def seen(self):
        """The pose as published: the truth plus at most `noise` metres."""
        r, d = a.noise * math.sqrt(rng.random()), rng.uniform(-math.pi, math.pi)
        return self.x + r * math.cos(d), self.y + r * math.sin(d), self.th


body = Body()
lock = threading.Lock()
ended = threading.Event()
report = {"kind": a.kind, "twists": 0, "clocks_heard": 0, "clocks_sent": 0, "odometry": 0,
          "bad_hash": [], "undecodable": [], "truth": {}, "max_speed": 0.0}


def to_map_of_odom(x, y, th):
    """The driver publishes in its own odom frame, whose origin is where it started."""
    ox, oy, oth = (float(v) for v in a.odom_origin.split(","))
    turn = oth - a.heading
    dx, dy = x - a.x, y - a.y
    c, s = math.cos(turn), math.sin(turn)
    return ox + c * dx - s * dy, oy + s * dx + c * dy, math.atan2(math.sin(th + turn), math.cos(th + turn))


def odometry(stamp, frame, x, y, th):
    sec = int(math.floor(stamp))
    ns = int(round((stamp - sec) * 1e9))
    if ns >= 1_000_000_000:
        sec, ns = sec + 1, ns - 1_000_000_000
    return rmw_node.odometry(sec, ns, frame, (x, y, th), (body.v, body.w))


def publish_pose(stamp, mission_key):
    """Odometry of the body as it is at `stamp` of the robot's clock."""
    x, y, th = body.seen()
    report["truth"][mission_key] = [body.x, body.y, body.th]
    report["max_speed"] = max(report["max_speed"], abs(body.v))
    if a.kind == "driver":
        x, y, th = to_map_of_odom(x, y, th)
        node.put(odom_pub, odometry(stamp, "odom", x, y, th))
    else:
        node.put(odom_pub, odometry(stamp, "map", x, y, th))
    report["odometry"] += 1


def check_key(k, ty):
    if not rmw_node.hash_ok(k, ty) and ty not in report["bad_hash"]:
        report["bad_hash"].append(ty)


def on_twist(s):
    with lock:
        check_key(str(s.key_expr), TWIST)
        try:
            m = store.deserialize_cdr(s.payload.to_bytes(), TWIST)
        except Exception as e:  # noqa: BLE001 - any failure to decode is the finding
            report["undecodable"].append(("cmd_vel", str(e)))
            return
        report["twists"] += 1
        body.command(m.linear.x, m.angular.z)


def on_clock(s):
    """cooperative: tether's clock is the robot's; each new tick is answered, stamped with it."""
    if a.kind != "cooperative":
        with lock:
            report["clocks_heard"] += 1
        return
    with lock:
        check_key(str(s.key_expr), CLOCK)
        m = store.deserialize_cdr(s.payload.to_bytes(), CLOCK)
        report["clocks_heard"] += 1
        t = m.clock.sec + m.clock.nanosec * 1e-9
        if body.t is not None and t < body.t - 1e-9:
            return
        body.advance(t)
        publish_pose(t, str(m.clock.sec * 1_000_000_000 + m.clock.nanosec))


def on_event(s):
    if b'"kind":"mission_end"' in s.payload.to_bytes():
        ended.set()


def wall_driver():
    """driver: a 50 Hz loop on the wall clock, stamped with UNIX time."""
    period = 1.0 / a.rate
    nxt = time.time()
    while not ended.is_set():
        nxt += period
        time.sleep(max(0.0, nxt - time.time()))
        now = time.time()
        with lock:
            body.advance(now)
            publish_pose(now, str(int(round(now * 1e9))))


def time_master():
    """gazebo: /clock every wall millisecond, odometry every 1 / rate s of sim time."""
    start = time.monotonic()
    every = 1.0 / a.rate
    next_odom = a.t0
    while not ended.is_set():
        sim = a.t0 + (time.monotonic() - start) * a.rtf
        sec = int(sim)
        with lock:
            node.put(clock_pub, bytes(store.serialize_cdr(
                T[CLOCK](clock=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int((sim - sec) * 1e9))), CLOCK)))
            report["clocks_sent"] += 1
            body.advance(sim)
            if sim >= next_odom:
                publish_pose(sim, str(int(round((sim - a.t0) * 1e9))))
                next_odom += every
        time.sleep(0.001)


subs = [node.subscribe("tether/ugv/cmd_vel", on_twist),
        node.subscribe("clock", on_clock),
        node.subscribe("tether/events", on_event)]
loop = {"driver": wall_driver, "gazebo": time_master}.get(a.kind)
if loop:
    threading.Thread(target=loop, daemon=True).start()
print("ready", flush=True)
ended.wait(timeout=a.timeout)
time.sleep(0.3)
with lock:
    report["driven"] = body.driven
    print(json.dumps(report), flush=True)
node.session.close()
