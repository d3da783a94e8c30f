"""Reads an MCAP file written by `tether export` with readers that share nothing with tether:
the `mcap` and `mcap-ros2-support` packages decode every message from the file's own ros2msg
schemas, and `rosbags` decodes every message's CDR again with its own ROS 2 Jazzy type store
and recomputes each type's RIHS01 hash. Prints one JSON object with what it found.

usage: python3 mcap_check.py FILE.mcap EVENTS.jsonl PINNED.json
"""
import json
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_typestore

path, log_path, pinned_path = sys.argv[1:4]
store = get_typestore(Stores.ROS2_JAZZY)
pinned = json.load(open(pinned_path))
log = [json.loads(l) for l in open(log_path) if l.strip()]

counts = {}
bad_hash = []
mismatch = []
uav = [l for l in log if l["kind"] == "uav"]
ugv = [l for l in log if l["kind"] == "ugv"]
seen = {}
with open(path, "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    summary = reader.get_summary()
    for schema in summary.schemas.values():
        if store.hash_rihs01(schema.name) != pinned[schema.name]:
            bad_hash.append(schema.name)
    for schema, channel, message, decoded in reader.iter_decoded_messages():
        topic = channel.topic
        i = counts.get(topic, 0)
        counts[topic] = i + 1
        # The same bytes, through an independent CDR decoder and type store.
        again = store.deserialize_cdr(message.data, schema.name)
        if topic == "/tether/events":
            if decoded.data != json.dumps(log[i], separators=(",", ":")) and json.loads(decoded.data) != log[i]:
                mismatch.append((topic, i))
            if again.data != decoded.data:
                mismatch.append((topic + " (rosbags)", i))
        elif topic == "/tether/uav/pose":
            want = uav[i]
            p = again.pose.position
            stamp = again.header.stamp.sec + again.header.stamp.nanosec * 1e-9
            if abs(p.x - want["x"]) > 1e-9 or abs(p.y - want["y"]) > 1e-9 or abs(stamp - want["t"]) > 1e-6:
                mismatch.append((topic, i))
            if again.header.frame_id != "map" or message.log_time != round(want["t"] * 1e9):
                mismatch.append((topic + " stamp", i))
        elif topic == "/tether/ugv/pose":
            want = ugv[i]
            q = again.pose.orientation
            import math
            yaw = 2 * math.atan2(q.z, q.w)
            d = (yaw - want["heading"] + math.pi) % (2 * math.pi) - math.pi
            if abs(again.pose.position.x - want["x"]) > 1e-9 or abs(d) > 1e-9:
                mismatch.append((topic, i))
        elif topic == "/tether/uav/fuel":
            if abs(again.data - uav[i]["fuel"]) > 1e-3 * max(1.0, abs(uav[i]["fuel"])):
                mismatch.append((topic, i))
        elif topic == "/tether/targets":
            if len(again.markers) != len(log[0]["targets"]):
                mismatch.append((topic, i))
        seen[topic] = schema.name

print(json.dumps({
    "counts": counts,
    "types": seen,
    "bad_hash": bad_hash,
    "mismatch": mismatch[:10],
    "statistics": summary.statistics.message_count if summary.statistics else None,
}))
