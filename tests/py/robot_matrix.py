"""The table of docs/ros2.md "What was tested": every kind of real_robot.py robot on the two-target
and the paper mission, at rtf 1 and 5, against the in-process mission time.

usage: python3 tests/py/robot_matrix.py [--rtf 1,5] [--missions two,paper] [--robots ...]
       (from the workspace root, after `cargo build --release`; needs rosbags and eclipse-zenoh)
Prints one markdown row per run as it finishes.
"""
import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TETHER = os.path.join(ROOT, "target", "release", "tether")
REAL = ["--lag", "0.3", "--accel", "0.5", "--noise", "0.02"]
# robot: (real_robot.py kind and options, tether run flags, whether it runs at any rtf)
ROBOTS = {
    "cooperative": (["cooperative"] + REAL, [], True),
    "gazebo": (["gazebo", "--t0", "1000"] + REAL, ["--clock", "external"], True),
    "driver": (["driver", "--rate", "50"] + REAL, ["--clock", "system"], False),
    "stall": (["cooperative", "--stall", "8"] + REAL, [], True),
}


def scenario(dir_, mission):
    text = open(os.path.join(ROOT, "scenarios", "paper.toml")).read()
    if mission == "two":
        a, b = text.index("points = ["), text.index("]\n\n[processing]") + 2
        text = text[:a] + "points = [[15.0, 35.0], [35.0, 35.0]]" + text[b:] + "\n[comms]\nmax_delay = 0.5\n"
    text = text.replace("[ugv]\n", "[ugv]\naccel = 0.5\npose_noise = 0.02\nlag = 0.3\n", 1)
    path = os.path.join(dir_, f"{mission}.toml")
    open(path, "w").write(text)
    return path


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def last_json(text):
    lines = [l for l in text.splitlines() if l.startswith("{")]
    return json.loads(lines[-1]) if lines else {}


def fly(dir_, sc, robot, rtf):
    args, flags, any_rtf = ROBOTS[robot]
    port = free_port()
    robot_args = list(args)
    if robot == "gazebo":
        robot_args += ["--rtf", str(rtf)]
    py = subprocess.Popen([sys.executable, os.path.join(ROOT, "tests", "py", "real_robot.py"),
                           str(port), "0"] + robot_args + ["--timeout", "900"],
                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert py.stdout.readline().strip() == "ready"
    log = os.path.join(dir_, f"{robot}-{os.path.basename(sc)}-{rtf}.jsonl")
    run = [TETHER, "run", sc, "--mode", "realtime", "--ugv", "external", "--ros-domain-id", "0",
           "--ros2-connect", f"tcp/127.0.0.1:{port}", "--events", log] + flags
    if robot != "gazebo":
        run += ["--rtf", str(rtf)]
    o = subprocess.run(run, capture_output=True, text=True)
    py.communicate(timeout=60)  # its report (a large JSON) must be read for it to exit
    check = subprocess.run([TETHER, "check", log], capture_output=True, text=True)
    lines = [json.loads(l) for l in open(log)] if os.path.exists(log) else []
    return o.returncode, last_json(o.stdout), lines, check.returncode == 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rtf", default="1,5")
    ap.add_argument("--missions", default="two,paper")
    ap.add_argument("--robots", default=",".join(ROBOTS))
    a = ap.parse_args()
    dir_ = tempfile.mkdtemp(prefix="robot-matrix-")
    print("| robot | clock | mission | rtf | in-process (s) | through the robot (s) | ratio | end | too_fast | depletions | check |")
    print("|---|---|---|---:|---:|---:|---:|---|---:|---:|---|")
    for mission in a.missions.split(","):
        sc = scenario(dir_, mission)
        ref = last_json(subprocess.run([TETHER, "sim", sc], capture_output=True, text=True).stdout)
        for robot in a.robots.split(","):
            for rtf in [float(r) for r in a.rtf.split(",")]:
                if not ROBOTS[robot][2] and rtf != 1:
                    continue
                code, s, lines, ok = fly(dir_, sc, robot, rtf)
                faults = [l for l in lines if l.get("kind") == "ugv_fault"]
                fast = sum(1 for l in faults if l.get("fault") == "too_fast")
                fatal = [l["fault"] for l in faults if l.get("fault") != "too_fast"]
                end = s.get("status", f"exit {code}") + (f" ({', '.join(fatal)} at {faults[-1]['t']:.2f} s)" if fatal else "")
                t, r = s.get("mission_time", 0.0), ref["mission_time"]
                clock = s.get("clock", "?")
                print(f"| {robot} | {clock} | {mission} | {s.get('rtf', 0):.2f} | {r:.2f} | {t:.2f} | "
                      f"{t / r:.2f} | {end} | {fast} | {s.get('fuel_depletions', '?')} | {'ok' if ok else 'FAILED'} |",
                      flush=True)


if __name__ == "__main__":
    main()
