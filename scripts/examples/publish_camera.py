#!/usr/bin/env python3
"""Publish camera frames into a GLIDE vehicle's camera service, as an external camera would.

An example for vendor SDKs and other foreign publishers (docs/camera-service.md describes the
service). Each frame is one iceoryx2 publish-subscribe sample: an `ImageHeader` user header
followed by the pixel bytes as a `u8` slice. After each send the event service of the same
name is notified, which wakes GLIDE's subscribers (the detector).

    publish_camera.py --service glide/glide/uav-search/camera/frames
    publish_camera.py --service S --width 1280 --height 720 --rate 10 --count 100
    publish_camera.py --service S --image photo.jpg
    publish_camera.py --service S --rects "10,10,110,90,0;300,200,380,300,2"

Without --image the frame is synthetic: coloured rectangles on a dark grey background, the
targets of the test model `models/squares-640.onnx` (red = class 0, green = 1, blue = 2). The
default rectangles scale with the frame; --rects places them in frame pixels (x2, y2
exclusive). With --image the file (PNG, JPEG, anything OpenCV reads) is published at its own
size, converted to RGB.

Frames are RGB8 with rows packed (stride = width * 3), frame_id counts from 1 and
capture_time_ns is time.monotonic_ns() (CLOCK_MONOTONIC on Linux) taken as the frame is
produced. Runs until --count frames are sent, or until Ctrl-C / SIGTERM.

Needs the `iceoryx2` Python package of the same version as GLIDE's crate (0.10.0,
scripts/requirements.txt) and numpy; --image also needs OpenCV (opencv-python-headless).
"""

import argparse
import ctypes
import sys
import time

import iceoryx2 as iox2
import numpy as np


class ImageHeader(ctypes.Structure):
    """Mirror of glide_messages::shm::ImageHeader: repr(C), 32 bytes, alignment 8."""

    _fields_ = [
        ("frame_id", ctypes.c_uint64),  # +1 per frame
        ("capture_time_ns", ctypes.c_uint64),  # CLOCK_MONOTONIC at exposure, ns
        ("width", ctypes.c_uint32),  # pixels per row
        ("height", ctypes.c_uint32),  # rows
        ("stride", ctypes.c_uint32),  # bytes per row, >= width * 3
        ("pixel_format", ctypes.c_uint32),  # 1 RGB8, 2 BGR8, 3 Mono8
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name GLIDE registers for this header (ImageHeader::TYPE_NAME)."""
        return "glide::ImageHeader"


PIXEL_FORMAT_RGB8 = 1

# The event id GLIDE's publishers notify after each sample (channel::SAMPLE_PUBLISHED).
SAMPLE_PUBLISHED = 1

# The camera service's settings, as GLIDE's default `[shm.camera]` section has them. If this
# script creates the service (it starts before GLIDE), these are its limits; if GLIDE created
# it, they are what the service must at least offer. Change them with the vehicle's section.
CAMERA = dict(
    subscriber_buffer=2,
    subscriber_max_borrowed=1,
    history=0,
    max_subscribers=2,
    max_publishers=1,
    max_nodes=4,
)
MAX_EVENT_ID = 15  # channel::MAX_EVENT_ID

# Model (a)'s class colours (RGB) and background grey.
COLOURS = [(235, 25, 20), (20, 230, 30), (25, 30, 240)]
BACKGROUND = 24

# Default rectangles on a 640 x 480 frame (x1, y1, x2, y2, class); scaled to other sizes.
# (Model (a) reports rectangles up to 136 px a side at its 640 px input, apart from each other.)
DEFAULT_RECTS = [(64, 60, 164, 140, 0), (280, 190, 370, 280, 1), (470, 330, 580, 420, 2)]


def default_rects(width: int, height: int):
    """DEFAULT_RECTS scaled to a `width` x `height` frame."""
    sx, sy = width / 640, height / 480
    return [(round(x1 * sx), round(y1 * sy), round(x2 * sx), round(y2 * sy), c) for x1, y1, x2, y2, c in DEFAULT_RECTS]


def parse_rects(text: str):
    """`x1,y1,x2,y2,c;...` -> [(x1, y1, x2, y2, c), ...]."""
    rects = []
    for part in filter(None, (p.strip() for p in text.split(";"))):
        fields = [int(v) for v in part.split(",")]
        if len(fields) != 5:
            raise argparse.ArgumentTypeError(f"rectangle {part!r}: want x1,y1,x2,y2,c")
        rects.append(tuple(fields))
    return rects


def synthetic_frame(width: int, height: int, rects) -> np.ndarray:
    """An RGB frame: `rects` filled with their class colours on the background grey."""
    img = np.full((height, width, 3), BACKGROUND, dtype=np.uint8)
    for x1, y1, x2, y2, c in rects:
        if c not in range(len(COLOURS)):
            sys.exit(f"rectangle class {c}: want 0 (red), 1 (green) or 2 (blue)")
        if not (0 <= x1 < x2 <= width and 0 <= y1 < y2 <= height):
            sys.exit(f"rectangle {(x1, y1, x2, y2)} is not inside the {width}x{height} frame")
        img[y1:y2, x1:x2] = COLOURS[c]
    return img


def image_frame(path: str) -> np.ndarray:
    """The image at `path` as an RGB frame."""
    import cv2  # only needed here

    bgr = cv2.imread(path, cv2.IMREAD_COLOR)
    if bgr is None:
        sys.exit(f"cannot read an image from {path}")
    return np.ascontiguousarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))


def open_camera(node, service_name: str, frame_bytes: int):
    """The publisher and notifier of `service_name`, opened (or created) with GLIDE's settings."""
    name = iox2.ServiceName.new(service_name)
    service = (
        node.service_builder(name)
        .publish_subscribe(iox2.Slice[ctypes.c_uint8])
        .user_header(ImageHeader)
        .enable_safe_overflow(True)
        .subscriber_max_buffer_size(CAMERA["subscriber_buffer"])
        .subscriber_max_borrowed_samples(CAMERA["subscriber_max_borrowed"])
        .history_size(CAMERA["history"])
        .max_subscribers(CAMERA["max_subscribers"])
        .max_publishers(CAMERA["max_publishers"])
        .max_nodes(CAMERA["max_nodes"])
        .open_or_create()
    )
    event = (
        node.service_builder(name)
        .event()
        .max_notifiers(CAMERA["max_publishers"])
        .max_listeners(CAMERA["max_subscribers"])
        .max_nodes(CAMERA["max_nodes"])
        .event_id_max_value(MAX_EVENT_ID)
        .open_or_create()
    )
    # The publisher's shared-memory segment is sized for frames of this many bytes.
    publisher = service.publisher_builder().initial_max_slice_len(frame_bytes).max_loaned_samples(1).create()
    notifier = event.notifier_builder().default_event_id(iox2.EventId.new(SAMPLE_PUBLISHED)).create()
    return publisher, notifier


def publish(publisher, notifier, frame: np.ndarray, frame_id: int) -> None:
    """Send one frame (header + pixels, copied into shared memory), then notify."""
    height, width, _ = frame.shape
    sample = publisher.loan_slice_uninit(frame.nbytes)
    header = sample.user_header().contents
    header.frame_id = frame_id
    # A real camera stamps its exposure time (in the host's CLOCK_MONOTONIC); a synthetic
    # frame is "exposed" now.
    header.capture_time_ns = time.monotonic_ns()
    header.width = width
    header.height = height
    header.stride = width * 3
    header.pixel_format = PIXEL_FORMAT_RGB8
    ctypes.memmove(sample.payload().as_ptr(), frame.ctypes.data, frame.nbytes)
    sample.assume_init().send()
    notifier.notify()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--service", required=True, help="full service name, <shm.prefix>/camera/frames")
    p.add_argument("--width", type=int, default=640, help="synthetic frame width (default 640)")
    p.add_argument("--height", type=int, default=480, help="synthetic frame height (default 480)")
    p.add_argument("--rate", type=float, default=20.0, help="frames per second (default 20)")
    p.add_argument("--count", type=int, default=0, help="frames to send, then exit (default: until Ctrl-C)")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--image", help="publish this image file (at its own size) instead of a synthetic frame")
    source.add_argument(
        "--rects", type=parse_rects, help='synthetic frame rectangles "x1,y1,x2,y2,c;..." (c: 0 red, 1 green, 2 blue)'
    )
    args = p.parse_args()
    if args.rate <= 0 or args.count < 0 or args.width <= 0 or args.height <= 0:
        p.error("--rate, --width and --height must be positive, --count at least 0")

    assert ctypes.sizeof(ImageHeader) == 32 and ctypes.alignment(ImageHeader) == 8
    if args.image:
        frame = image_frame(args.image)
    else:
        rects = args.rects if args.rects is not None else default_rects(args.width, args.height)
        frame = synthetic_frame(args.width, args.height, rects)

    # Quiet iceoryx2's start-up notes (e.g. that it runs on its default config) unless
    # IOX2_LOG_LEVEL says otherwise.
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    # iceoryx2 turns SIGINT / SIGTERM into a failing node.wait(), so the loop ends cleanly.
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    publisher, notifier = open_camera(node, args.service, frame.nbytes)
    height, width, _ = frame.shape
    print(f"publishing {width}x{height} RGB8 at {args.rate:g} Hz to {args.service}", file=sys.stderr, flush=True)

    period_ns = int(1e9 / args.rate)
    next_ns = time.monotonic_ns()
    frame_id = 0
    try:
        while True:
            frame_id += 1
            publish(publisher, notifier, frame, frame_id)
            if frame_id == args.count:
                break
            next_ns += period_ns
            node.wait(iox2.Duration.from_nanos(max(0, next_ns - time.monotonic_ns())))
    except (iox2.NodeWaitFailure, KeyboardInterrupt):
        pass  # Ctrl-C / SIGTERM while waiting for the next frame's time
    print(f"sent {frame_id} frames", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
