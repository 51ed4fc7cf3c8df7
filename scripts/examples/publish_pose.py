#!/usr/bin/env python3
"""Publish poses into a GLIDE vehicle's pose service, as an external localiser would.

An example for localisers that run in their own process (a LiDAR-inertial odometry, an EKF
such as robot_localization behind a small bridge, a vendor INS driver): each pose is one
iceoryx2 publish-subscribe sample whose payload is a `PoseSample` (actors/pose/README.md
documents the layout), followed by a notify on the event service of the same name, which
wakes GLIDE's subscriber.

    publish_pose.py --service glide/glide/ugv/pose/samples
    publish_pose.py --service S --x 5 --y 10 --heading-deg 30 --speed 1.5 --rate 20 --count 100
    publish_pose.py --service S --quality 6 --sigma 0.05     # a localiser without RTK

The pose is synthetic: a straight drive from (--x, --y) in fleet ENU metres, heading
--heading-deg (ENU yaw: 0 = east, 90 = north, counter-clockwise) at --speed m/s. time_us is
time.monotonic_ns() // 1000 (CLOCK_MONOTONIC on Linux) at the pose. Runs until --count poses
are sent, or until Ctrl-C / SIGTERM.

Needs the `iceoryx2` Python package of the same version as GLIDE's crate (0.10.0,
scripts/requirements.txt).
"""

import argparse
import ctypes
import math
import sys
import time

import iceoryx2 as iox2


class PoseSample(ctypes.Structure):
    """Mirror of glide_pose::PoseSample: repr(C), 88 bytes, alignment 8."""

    _fields_ = [
        ("time_us", ctypes.c_uint64),  # CLOCK_MONOTONIC, microseconds
        ("x_m", ctypes.c_double),  # fleet ENU east of the body centre
        ("y_m", ctypes.c_double),  # north
        ("z_m", ctypes.c_double),  # up
        ("heading_rad", ctypes.c_double),  # ENU yaw, 0 = east, pi/2 = north
        ("roll_rad", ctypes.c_double),  # NaN = unknown
        ("pitch_rad", ctypes.c_double),  # NaN = unknown
        ("speed_mps", ctypes.c_double),  # NaN = unknown
        ("position_sigma_m", ctypes.c_double),  # horizontal 1 sigma (DRMS); NaN = unknown
        ("heading_sigma_rad", ctypes.c_double),  # NaN = unknown
        ("quality", ctypes.c_uint8),  # GGA code: 4 RTK fixed, 5 float, 1 single, 6 dead reckoning
        ("reserved", ctypes.c_uint8 * 7),  # zero
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name GLIDE registers for this payload (PoseSample::TYPE_NAME)."""
        return "glide::PoseSample"


# The event id GLIDE's publishers notify after each sample (channel::SAMPLE_PUBLISHED).
SAMPLE_PUBLISHED = 1
MAX_EVENT_ID = 15  # channel::MAX_EVENT_ID
# The pose service's limits (glide_pose::shell::shm::SERVICE_LIMITS).
LIMITS = dict(subscriber_buffer=8, history=1, max_subscribers=4, max_publishers=2, max_nodes=8)


def open_pose_service(node, service_name: str):
    """The publisher and notifier of `service_name`, opened (or created) with GLIDE's limits."""
    name = iox2.ServiceName.new(service_name)
    service = (
        node.service_builder(name)
        .publish_subscribe(PoseSample)
        .enable_safe_overflow(True)
        .subscriber_max_buffer_size(LIMITS["subscriber_buffer"])
        .history_size(LIMITS["history"])
        .max_subscribers(LIMITS["max_subscribers"])
        .max_publishers(LIMITS["max_publishers"])
        .max_nodes(LIMITS["max_nodes"])
        .open_or_create()
    )
    event = (
        node.service_builder(name)
        .event()
        .max_notifiers(LIMITS["max_publishers"])
        .max_listeners(LIMITS["max_subscribers"])
        .max_nodes(LIMITS["max_nodes"])
        .event_id_max_value(MAX_EVENT_ID)
        .open_or_create()
    )
    publisher = service.publisher_builder().create()
    notifier = event.notifier_builder().default_event_id(iox2.EventId.new(SAMPLE_PUBLISHED)).create()
    return publisher, notifier


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--service", required=True, help="full service name, <shm.prefix>/pose/samples")
    p.add_argument("--x", type=float, default=0.0, help="start east, m (default 0)")
    p.add_argument("--y", type=float, default=0.0, help="start north, m (default 0)")
    p.add_argument("--heading-deg", type=float, default=90.0, help="ENU yaw, degrees (default 90, north)")
    p.add_argument("--speed", type=float, default=1.0, help="m/s (default 1)")
    p.add_argument("--quality", type=int, default=4, help="GGA fix-quality code (default 4, RTK fixed)")
    p.add_argument("--sigma", type=float, default=float("nan"), help="position 1 sigma, m (default unknown)")
    p.add_argument("--rate", type=float, default=20.0, help="poses per second (default 20)")
    p.add_argument("--count", type=int, default=0, help="poses to send, then exit (default: until Ctrl-C)")
    args = p.parse_args()
    if args.rate <= 0 or args.count < 0 or not 0 <= args.quality <= 255:
        p.error("--rate must be positive, --count at least 0, --quality 0..255")
    assert ctypes.sizeof(PoseSample) == 88 and ctypes.alignment(PoseSample) == 8

    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    publisher, notifier = open_pose_service(node, args.service)
    print(f"publishing poses at {args.rate:g} Hz to {args.service}", file=sys.stderr, flush=True)

    yaw = math.radians(args.heading_deg)
    period_ns = int(1e9 / args.rate)
    start_ns = next_ns = time.monotonic_ns()
    sent = 0
    try:
        while True:
            now_ns = time.monotonic_ns()
            t = (now_ns - start_ns) * 1e-9
            sample = PoseSample(
                time_us=now_ns // 1000,
                x_m=args.x + args.speed * t * math.cos(yaw),
                y_m=args.y + args.speed * t * math.sin(yaw),
                z_m=0.0,
                heading_rad=math.atan2(math.sin(yaw), math.cos(yaw)),
                roll_rad=float("nan"),
                pitch_rad=float("nan"),
                speed_mps=args.speed,
                position_sigma_m=args.sigma,
                heading_sigma_rad=float("nan"),
                quality=args.quality,
            )
            publisher.send_copy(sample)
            notifier.notify()
            sent += 1
            if sent == args.count:
                break
            next_ns += period_ns
            node.wait(iox2.Duration.from_nanos(max(0, next_ns - time.monotonic_ns())))
    except (iox2.NodeWaitFailure, KeyboardInterrupt):
        pass  # Ctrl-C / SIGTERM while waiting for the next pose's time
    print(f"sent {sent} poses", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
