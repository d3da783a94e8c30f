"""Plays rmw_zenohd's part for a live `tether run --ros2` mission and judges what arrives with
a decoder of its own: a Zenoh router listens where --ros2-connect points, subscribes to the
domain's data keys and to its ROS 2 liveliness tokens, and `rosbags` (its own ROS 2 Jazzy type
store) decodes every sample's CDR and recomputes the key's RIHS01 hash. After the mission it
compares the samples with the event log the world wrote. Prints one JSON report.

usage: python3 ros2_live.py PORT DOMAIN EVENTS.jsonl   (prints "ready" once listening)
"""
import json
import math
import sys
import threading
import time

import zenoh
from rosbags.typesys import Stores, get_typestore

port, domain, log_path = sys.argv[1], sys.argv[2], sys.argv[3]
store = get_typestore(Stores.ROS2_JAZZY)
conf = zenoh.Config()
conf.insert_json5("mode", '"router"')
conf.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
conf.insert_json5("scouting/multicast/enabled", "false")
session = zenoh.open(conf)
lock = threading.Lock()
samples = []
tokens = set()
ended = threading.Event()


def on_sample(s):
    att = s.attachment.to_bytes() if s.attachment is not None else b""
    payload = s.payload.to_bytes()
    key = str(s.key_expr)
    with lock:
        samples.append((key, payload, att))
    if "/tether/events/" in "/" + key and b'"kind":"mission_end"' in payload:
        ended.set()


def on_token(s):
    with lock:
        if s.kind == zenoh.SampleKind.PUT:
            tokens.add(str(s.key_expr))


sub = session.declare_subscriber(f"{domain}/**", on_sample)
lsub = session.liveliness().declare_subscriber(f"@ros2_lv/{domain}/**", on_token, history=True)
print("ready", flush=True)
ended.wait(timeout=120)
time.sleep(0.5)
for _ in range(100):
    lines = [l for l in open(log_path).read().splitlines() if l.strip()]
    if lines and '"kind":"mission_end"' in lines[-1]:
        break
    time.sleep(0.1)
log = [json.loads(l) for l in lines]

report = {"bad_attachment": 0, "bad_hash": [], "undecodable": [], "counts": {}, "mismatch": [],
          "tokens": sorted(tokens), "seq_gaps": 0}
last_seq = {}
uav_at = {round(l["t"] * 1e9): l for l in log if l["kind"] == "uav"}
ugv_at = {round(l["t"] * 1e9): l for l in log if l["kind"] == "ugv"}
events = []
with lock:
    got = list(samples)
for key, payload, att in got:
    parts = key.split("/")
    dds, rihs = parts[-2], parts[-1]
    topic = "/" + "/".join(parts[1:-2])
    pkg, _, _, name = dds.split("::")
    ros = f"{pkg}/msg/{name[:-1]}"
    report["counts"][topic] = report["counts"].get(topic, 0) + 1
    if len(att) != 33 or att[16] != 16:
        report["bad_attachment"] += 1
    else:
        seq = int.from_bytes(att[:8], "little", signed=True)
        if key in last_seq and seq != last_seq[key] + 1:
            report["seq_gaps"] += 1
        last_seq[key] = seq
    if store.hash_rihs01(ros) != rihs and ros not in report["bad_hash"]:
        report["bad_hash"].append(ros)
    try:
        msg = store.deserialize_cdr(payload, ros)
    except Exception as e:  # noqa: BLE001 - any failure to decode is the finding
        report["undecodable"].append((topic, str(e)))
        continue
    if topic == "/tether/events":
        events.append(msg.data)
    elif topic in ("/tether/uav/pose", "/tether/ugv/pose"):
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        want = (uav_at if "uav" in topic else ugv_at).get(ns)
        if want is None or abs(msg.pose.position.x - want["x"]) > 1e-9 or abs(msg.pose.position.y - want["y"]) > 1e-9 or msg.header.frame_id != "map":
            report["mismatch"].append((topic, ns))
        elif "ugv" in topic:
            q = msg.pose.orientation
            d = (2 * math.atan2(q.z, q.w) - want["heading"] + math.pi) % (2 * math.pi) - math.pi
            if abs(d) > 1e-9:
                report["mismatch"].append((topic + " heading", ns))
# The events are the log's lines, in order (a few may be missing, none invented).
it = iter(lines)
if not all(any(e == l for l in it) for e in events):
    report["mismatch"].append(("/tether/events", "not a subsequence of the log"))
report["log_lines"] = len(lines)
print(json.dumps(report))
session.close()
