"""Decode an appeal MCAP recording with tools appeal did not write, and compare with its trace.

Usage: check_mcap.py RUN.mcap TRACE.json

* mcap (Foxglove's reference reader) + mcap-ros2-support decode every message: the CDR channels
  with the ros2msg schema in the file, the JSON channels with json.loads.
* rosbags opens the file as a ROS 2 bag and deserializes every CDR message with its own
  (Jazzy) type definitions.
* The scan ranges, odometry poses and twists, commands and true poses decoded by both equal
  the values appeal's run loop produced (TRACE.json), step by step.

Prints `mcap-interop: N checks passed, 0 failed` and exits 1 on any failure.
"""

import json
import math
import sys

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

failures = []
checks = 0


def check(ok, what):
    global checks
    checks += 1
    if not ok:
        failures.append(what)


def yaw(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def angle_close(a, b):
    return abs(math.remainder(a - b, 2.0 * math.pi)) < 1e-9


def expected_ranges(step):
    """appeal's ranges as REP 117 float32: a miss is +inf, a hit stays under range_max."""
    rmax = np.float32(step["range_max"])
    below = np.nextafter(rmax, np.float32(0))
    out = []
    for r in step["ranges"]:
        r = float(r)
        if math.isfinite(r) and r < step["range_max"]:
            out.append(min(np.float32(r), below))
        else:
            out.append(np.float32(np.inf))
    return np.array(out, dtype=np.float32)


def same_ranges(got, step):
    return np.array_equal(np.asarray(got, dtype=np.float32), expected_ranges(step))


def check_streams(name, msgs, trace):
    """msgs: topic -> list of (log_time, decoded)."""
    by_t = {s["t_ns"]: s for s in trace}
    scans = msgs.get("/scan", [])
    check(len(scans) > 0, f"{name}: no /scan")
    for t, m in scans:
        s = by_t.get(t)
        check(s is not None and same_ranges(m.ranges, s), f"{name}: /scan at {t} ns")
    odoms = msgs.get("/odom", [])
    cmds = msgs.get("/cmd_vel", [])
    tfs = msgs.get("/tf", [])
    check(len(odoms) == len(trace), f"{name}: {len(odoms)} /odom for {len(trace)} steps")
    check(len(cmds) == len(trace), f"{name}: {len(cmds)} /cmd_vel for {len(trace)} steps")
    check(len(tfs) == len(trace), f"{name}: {len(tfs)} /tf for {len(trace)} steps")
    for (t, o), (tc, c), (tt, tf), s in zip(odoms, cmds, tfs, trace):
        check(t == tc == tt == s["t_ns"], f"{name}: times at step {s['t_ns']}")
        stamp = o.header.stamp.sec * 1_000_000_000 + o.header.stamp.nanosec
        check(stamp == s["t_ns"], f"{name}: /odom stamp {stamp} vs {s['t_ns']}")
        p = o.pose.pose
        x, y, th = s["odometry"]
        check(p.position.x == x and p.position.y == y, f"{name}: /odom position at {t}")
        check(angle_close(yaw(p.orientation), th), f"{name}: /odom yaw at {t}")
        v, w = s["velocity"]
        check(o.twist.twist.linear.x == v and o.twist.twist.angular.z == w, f"{name}: /odom twist at {t}")
        v, w = s["command"]
        check(c.linear.x == v and c.angular.z == w, f"{name}: /cmd_vel at {t}")
        frames = {(x.header.frame_id, x.child_frame_id): x.transform for x in tf.transforms}
        check(set(frames) == {("map", "odom"), ("odom", "base_link"), ("map", "truth/base_link")},
              f"{name}: /tf frames at {t}: {sorted(frames)}")
        truth = frames.get(("map", "truth/base_link"))
        if truth is not None:
            x, y, th = s["truth"]
            check(truth.translation.x == x and truth.translation.y == y
                  and angle_close(yaw(truth.rotation), th), f"{name}: truth at {t}")


def read_mcap(path):
    factory = DecoderFactory()
    decoders = {}
    msgs = {}
    total = 0
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        header = reader.get_header()
        check(header.profile == "ros2", f"mcap: profile {header.profile!r}")
        for schema, channel, message in reader.iter_messages():
            total += 1
            if channel.message_encoding == "cdr":
                key = channel.id
                if key not in decoders:
                    decoders[key] = factory.decoder_for("cdr", schema)
                    check(schema.encoding == "ros2msg", f"{channel.topic}: schema {schema.encoding}")
                decoded = decoders[key](message.data)
            elif channel.message_encoding == "json":
                decoded = json.loads(message.data)
            else:
                check(False, f"{channel.topic}: encoding {channel.message_encoding}")
                continue
            msgs.setdefault(channel.topic, []).append((message.log_time, decoded))
    check(summary is not None and summary.statistics.message_count == total,
          f"mcap: decoded {total} messages, statistics say "
          f"{summary.statistics.message_count if summary else None}")
    check(summary is not None and len(summary.chunk_indexes) > 0, "mcap: no chunk index")
    return msgs, total


def read_rosbags(path):
    store = get_typestore(Stores.ROS2_JAZZY)
    msgs = {}
    total = 0
    with Reader(path) as reader:
        for conn, t, raw in reader.messages():
            total += 1
            if conn.ext.serialization_format != "cdr":
                continue
            msgs.setdefault(conn.topic, []).append((t, store.deserialize_cdr(raw, conn.msgtype)))
        check(reader.message_count == total, f"rosbags: {total} of {reader.message_count} messages")
        topics = reader.topics
        check(topics["/scan"].msgtype == "sensor_msgs/msg/LaserScan", "rosbags: /scan type")
        qos = [c.ext.offered_qos_profiles for c in reader.connections if c.topic == "/map"]
        check(qos and qos[0] and qos[0][0].durability.name == "TRANSIENT_LOCAL",
              f"rosbags: /map is not latched: {qos}")
    return msgs, total


def main():
    path, trace_path = sys.argv[1], sys.argv[2]
    with open(trace_path) as f:
        trace = json.load(f)
    for s in trace:
        s["ranges"] = [float(r) for r in s["ranges"]]
    m_msgs, m_total = read_mcap(path)
    check_streams("mcap", m_msgs, trace)
    r_msgs, r_total = read_rosbags(path)
    check(r_total == m_total, f"rosbags read {r_total} messages, mcap {m_total}")
    check_streams("rosbags", r_msgs, trace)
    # The execution layer's records decode as JSON and match in number.
    decisions = m_msgs.get("/appeal/decisions", [])
    approaches = m_msgs.get("/appeal/approach_points", [])
    check(len(decisions) > 0 and all("expansion" in d for _, d in decisions), "decisions")
    check(len(approaches) > 0 and all(a["format"] for _, a in approaches), "approach points")
    check(len(m_msgs.get("/map", [])) == 1, "one /map")
    for name in ("/plan", "/appeal/target", "/appeal/alternatives"):
        check(len(m_msgs.get(name, [])) == len(decisions), f"{name}: one per decision")
    print(f"decoded {m_total} messages with mcap + mcap-ros2-support and with rosbags")
    for f in failures[:20]:
        print("FAIL:", f)
    print(f"mcap-interop: {checks - len(failures)} checks passed, {len(failures)} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
