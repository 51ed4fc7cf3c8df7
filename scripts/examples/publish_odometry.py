#!/usr/bin/env python3
"""Publish nav_msgs/msg/Odometry over Zenoh as a ROS 2 node on rmw_zenoh would, without ROS.

An example (and the end-to-end test's peer) for GLIDE's `kind = "ros-odometry"` pose
source: each message is one Zenoh put on rmw_zenoh's key for the topic,

    <domain_id>/<topic>/nav_msgs::msg::dds_::Odometry_/<type hash>

whose payload is the message in CDR (a 4-byte encapsulation header, 00 01 little endian or
00 00 big endian with --big-endian, then plain CDR: every primitive aligned to its size from
the byte after the header; strings as a uint32 length counting the NUL, the bytes, the NUL).
rmw_zenoh's attachment (sequence number, timestamp, GID) is not sent: a reader does not need it.

    publish_odometry.py --connect tcp/127.0.0.1:7447
    publish_odometry.py --listen tcp/127.0.0.1:7500 --x 3 --y 4 --yaw-deg 30 --sigma 0.05 --count 20

The pose is fixed: (--x, --y, --z) in the stack's `map` frame (ENU), yaw --yaw-deg, a
diagonal x/y covariance of --sigma squared, a forward speed --speed; header.stamp is the
UNIX time at each put (minus --age seconds). Before the first put the script waits (up to
--wait seconds) until a subscriber matches the key, so a subscriber that is up receives
every message; it then puts --bad undecodable payloads, then --count messages at --rate Hz,
and exits 0 (1 if no subscriber matched in time). With --hold it keeps the session open
after the last put until its standard input closes (a test closes it once it has what it
waited for, so nothing in flight is cut off by the session's close).

Needs the `eclipse-zenoh` Python package (1.10, the Rust crate's version).
"""

import argparse
import json
import math
import struct
import sys
import time

import zenoh

TYPE_NAME = "nav_msgs::msg::dds_::Odometry_"


def cdr_odometry(stamp_s, frame, child, pos, quat, pose_cov, lin, ang, twist_cov, big=False):
    end = ">" if big else "<"
    out = bytearray(b"\x00\x00\x00\x00" if big else b"\x00\x01\x00\x00")

    def pack(fmt, *v):
        while (len(out) - 4) % struct.calcsize(fmt):
            out.append(0)
        out.extend(struct.pack(end + fmt, *v))

    def string(s):
        b = s.encode() + b"\x00"
        pack("I", len(b))
        out.extend(b)

    sec = math.floor(stamp_s)
    pack("i", sec)
    pack("I", min(int((stamp_s - sec) * 1e9), 999_999_999))
    string(frame)
    string(child)
    for v in list(pos) + list(quat) + list(pose_cov) + list(lin) + list(ang) + list(twist_cov):
        pack("d", v)
    return bytes(out)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--connect", action="append", default=[], help="endpoint to connect to (repeatable)")
    p.add_argument("--listen", action="append", default=[], help="endpoint to listen on (repeatable)")
    p.add_argument("--domain-id", type=int, default=0)
    p.add_argument("--topic", default="odometry/filtered")
    p.add_argument("--type-hash", default="RIHS01_" + "0" * 64, help="the key's last chunk")
    p.add_argument("--x", type=float, default=0.0)
    p.add_argument("--y", type=float, default=0.0)
    p.add_argument("--z", type=float, default=0.0)
    p.add_argument("--yaw-deg", type=float, default=0.0)
    p.add_argument("--speed", type=float, default=0.0)
    p.add_argument("--sigma", type=float, default=0.05, help="x and y standard deviation, m")
    p.add_argument("--age", type=float, default=0.0, help="stamp this many seconds in the past")
    p.add_argument("--rate", type=float, default=20.0)
    p.add_argument("--count", type=int, default=10)
    p.add_argument("--bad", type=int, default=0, help="undecodable payloads to put first")
    p.add_argument("--big-endian", action="store_true")
    p.add_argument("--wait", type=float, default=60.0, help="seconds to wait for a subscriber")
    p.add_argument("--hold", action="store_true", help="after the last put, wait for stdin to close")
    a = p.parse_args()

    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps("peer"))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("connect/endpoints", json.dumps(a.connect))
    conf.insert_json5("listen/endpoints", json.dumps(a.listen))
    key = f"{a.domain_id}/{a.topic.lstrip('/')}/{TYPE_NAME}/{a.type_hash}"
    yaw = math.radians(a.yaw_deg)
    quat = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    pose_cov = [0.0] * 36
    pose_cov[0] = pose_cov[7] = a.sigma**2
    with zenoh.open(conf) as session:
        pub = session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)
        deadline = time.monotonic() + a.wait
        while not pub.matching_status.matching:
            if time.monotonic() > deadline:
                print(f"publish_odometry: no subscriber matched {key} in {a.wait} s", file=sys.stderr)
                return 1
            time.sleep(0.01)
        for _ in range(a.bad):
            pub.put(b"\x00\x01\x00\x00\x01\x02")
        for _ in range(a.count):
            payload = cdr_odometry(
                time.time() - a.age, "map", "base_link", (a.x, a.y, a.z), quat, pose_cov,
                (a.speed, 0.0, 0.0), (0.0, 0.0, 0.0), [0.0] * 36, a.big_endian,
            )
            pub.put(payload)
            time.sleep(1.0 / a.rate)
        print(f"publish_odometry: {a.bad} bad and {a.count} messages on {key}", flush=True)
        if a.hold:
            sys.stdin.read()
    return 0


if __name__ == "__main__":
    sys.exit(main())
