#!/usr/bin/env python3
"""Read point clouds from a GLIDE ground vehicle's LiDAR point-cloud service, as any consumer on
the host would (a logger, a viewer, a second localiser).

Each revolution of the VLP-32C is one iceoryx2 publish-subscribe sample: a `CloudHeader` user
header followed by `points` 16-byte `CloudPoint`s (x, y, z, dt_us as little-endian float32:
metres east and north of the fleet datum and above the vehicle's ground plane, every return
motion-compensated, and microseconds after the header's start_time_ns). The vehicle notifies
the event service of the same name after each send; this reader sleeps on it.

    read_cloud.py --service glide/glide/ugv/lidar/points
    read_cloud.py --service S --count 5 --timeout-s 30

Prints one JSON line per cloud: seq, the times (CLOCK_MONOTONIC ns) and the reader's own
monotonic time on receipt, the point count, the points' bounding box and how many are above
0.3 m. Exits 1 if no cloud arrives within --timeout-s.

Needs the `iceoryx2` Python package of the same version as GLIDE's crate (0.10.0,
scripts/requirements.txt) and numpy.
"""

import argparse
import ctypes
import json
import sys
import time

import iceoryx2 as iox2
import numpy as np


class CloudHeader(ctypes.Structure):
    """Mirror of glide_messages::shm::CloudHeader: repr(C), 32 bytes, alignment 8."""

    _fields_ = [
        ("seq", ctypes.c_uint64),  # +1 per revolution published
        ("start_time_ns", ctypes.c_uint64),  # first firing, CLOCK_MONOTONIC ns
        ("end_time_ns", ctypes.c_uint64),  # last firing
        ("points", ctypes.c_uint32),  # CloudPoints in the payload
        ("point_stride", ctypes.c_uint32),  # 16
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name GLIDE registers for this header (CloudHeader::TYPE_NAME)."""
        return "glide::CloudHeader"


# The service's settings, as GLIDE's default `[shm.cloud]` section has them.
CLOUD = dict(
    subscriber_buffer=2,
    subscriber_max_borrowed=1,
    history=0,
    max_subscribers=2,
    max_publishers=1,
    max_nodes=4,
)
MAX_EVENT_ID = 15  # channel::MAX_EVENT_ID
POINT = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("dt_us", "<f4")])


def open_cloud(node, service_name: str):
    """A subscriber and a listener on `service_name`, opened (or created) with GLIDE's settings."""
    name = iox2.ServiceName.new(service_name)
    service = (
        node.service_builder(name)
        .publish_subscribe(iox2.Slice[ctypes.c_uint8])
        .user_header(CloudHeader)
        .enable_safe_overflow(True)
        .subscriber_max_buffer_size(CLOUD["subscriber_buffer"])
        .subscriber_max_borrowed_samples(CLOUD["subscriber_max_borrowed"])
        .history_size(CLOUD["history"])
        .max_subscribers(CLOUD["max_subscribers"])
        .max_publishers(CLOUD["max_publishers"])
        .max_nodes(CLOUD["max_nodes"])
        .open_or_create()
    )
    event = (
        node.service_builder(name)
        .event()
        .max_notifiers(CLOUD["max_publishers"])
        .max_listeners(CLOUD["max_subscribers"])
        .max_nodes(CLOUD["max_nodes"])
        .event_id_max_value(MAX_EVENT_ID)
        .open_or_create()
    )
    return service.subscriber_builder().create(), event.listener_builder().create()


def summary(sample) -> dict:
    """One cloud as a JSON-able summary."""
    header = sample.user_header().contents
    if header.point_stride != POINT.itemsize:
        raise SystemExit(f"point stride {header.point_stride}, want {POINT.itemsize}")
    raw = ctypes.string_at(sample.payload().as_ptr(), header.points * header.point_stride)
    pts = np.frombuffer(raw, dtype=POINT)
    out = {
        "seq": header.seq,
        "start_time_ns": header.start_time_ns,
        "end_time_ns": header.end_time_ns,
        "received_ns": time.monotonic_ns(),
        "points": int(header.points),
    }
    if len(pts):
        out["min"] = [float(pts[k].min()) for k in ("x", "y", "z")]
        out["max"] = [float(pts[k].max()) for k in ("x", "y", "z")]
        out["above_0_3_m"] = int((pts["z"] > 0.3).sum())
        out["max_dt_us"] = float(pts["dt_us"].max())
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--service", required=True, help="full service name, <shm.prefix>/lidar/points")
    p.add_argument("--count", type=int, default=1, help="clouds to read, then exit (default 1)")
    p.add_argument("--timeout-s", type=float, default=10.0, help="give up after this long without a cloud")
    args = p.parse_args()
    assert ctypes.sizeof(CloudHeader) == 32 and ctypes.alignment(CloudHeader) == 8

    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    subscriber, listener = open_cloud(node, args.service)
    got = 0
    deadline = time.monotonic() + args.timeout_s
    while got < args.count:
        sample = subscriber.receive()
        if sample is None:
            left = deadline - time.monotonic()
            if left <= 0:
                print(f"no cloud on {args.service} within {args.timeout_s:g} s", file=sys.stderr)
                return 1
            listener.timed_wait(iox2.Duration.from_secs_f64(min(left, 1.0)))
            continue
        print(json.dumps(summary(sample)), flush=True)
        sample.delete()
        got += 1
        deadline = time.monotonic() + args.timeout_s
    return 0


if __name__ == "__main__":
    sys.exit(main())
