"""Watch a running tether mission from Python: print its event-log lines as they happen.

    pip install eclipse-zenoh==1.10.2
    python3 examples/watch.py MISSION ENDPOINT      # e.g. m1 tcp/192.168.1.10:7447

ENDPOINT is any of the mission's processes' --listen endpoints. Each line is the same JSON
object the event log file holds (docs/events.md); the script ends after mission_end.
"""

import json
import sys

import zenoh

mission, endpoint = sys.argv[1], sys.argv[2]
conf = zenoh.Config()
conf.insert_json5("mode", '"peer"')
conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
conf.insert_json5("scouting/multicast/enabled", "false")
with zenoh.open(conf) as session:
    events = session.declare_subscriber(f"tether/{mission}/telemetry/events")
    for sample in events:
        line = sample.payload.to_string()
        print(line, flush=True)
        if json.loads(line)["kind"] == "mission_end":
            break
