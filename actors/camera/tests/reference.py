"""Reference frames for tests/convert_reference.rs, made and converted by OpenCV.

Usage: reference.py OUT_DIR

Writes, for each case, the camera-side bytes (`NAME.in`) and OpenCV's RGB8 conversion of
them (`NAME.rgb`, rows packed), and `cases.txt` with one line per case:
`NAME FORMAT WIDTH HEIGHT STRIDE` (FORMAT yuyv | nv12 | mjpeg; STRIDE of the input rows, 0
for JPEG).

- YUYV and NV12: random bytes (every Y, U, V value, the clamped extremes included),
  converted with cv2.COLOR_YUV2RGB_YUYV / COLOR_YUV2RGB_NV12 (BT.601, limited range).
- MJPEG: a smooth synthetic picture with hard edges, encoded by OpenCV (libjpeg-turbo) at
  4:2:0, 4:2:2, 4:4:4 and in grey, at a size that is not a whole number of blocks, and
  decoded by OpenCV; and the 4:2:2 one without its Huffman tables, as UVC cameras send
  frames (libjpeg writes the standard tables, which a decoder must then assume).
"""

import os
import sys

import cv2
import numpy as np


def picture(width, height):
    y, x = np.mgrid[0:height, 0:width].astype(np.float32)
    rgb = np.stack(
        [
            255 * x / max(width - 1, 1),
            255 * y / max(height - 1, 1),
            127 + 120 * np.sin(x / 7.0) * np.cos(y / 5.0),
        ],
        axis=-1,
    )
    # A filled square and a disc: edges where chroma subsampling shows.
    rgb[height // 5 : height // 2, width // 6 : width // 3] = (235, 25, 20)
    disc = (x - 0.7 * width) ** 2 + (y - 0.6 * height) ** 2 < (0.15 * min(width, height)) ** 2
    rgb[disc] = (20, 230, 30)
    return np.clip(rgb, 0, 255).astype(np.uint8)


def without_huffman_tables(jpg):
    """The JPEG's bytes with every DHT segment before the scan removed."""
    out, i = bytearray(jpg[:2]), 2
    while jpg[i + 1] != 0xDA:
        length = int.from_bytes(jpg[i + 2 : i + 4], "big")
        if jpg[i + 1] != 0xC4:
            out += jpg[i : i + 2 + length]
        i += 2 + length
    out += jpg[i:]
    return bytes(out)


def main():
    out = sys.argv[1]
    rng = np.random.default_rng(20240611)
    cases = []

    def save(name, fmt, width, height, stride, data, rgb):
        with open(os.path.join(out, name + ".in"), "wb") as f:
            f.write(data)
        assert rgb.shape == (height, width, 3) and rgb.dtype == np.uint8, rgb.shape
        with open(os.path.join(out, name + ".rgb"), "wb") as f:
            f.write(np.ascontiguousarray(rgb).tobytes())
        cases.append(f"{name} {fmt} {width} {height} {stride}")

    for width, height in [(64, 36), (318, 7)]:
        yuyv = rng.integers(0, 256, size=(height, width, 2), dtype=np.uint8)
        save(f"yuyv-{width}x{height}", "yuyv", width, height, width * 2, yuyv.tobytes(),
             cv2.cvtColor(yuyv, cv2.COLOR_YUV2RGB_YUYV))
    for width, height in [(64, 36), (318, 10)]:
        nv12 = rng.integers(0, 256, size=(height * 3 // 2, width), dtype=np.uint8)
        save(f"nv12-{width}x{height}", "nv12", width, height, width, nv12.tobytes(),
             cv2.cvtColor(nv12, cv2.COLOR_YUV2RGB_NV12))

    width, height = 203, 117
    rgb = picture(width, height)
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    samplings = {
        "420": cv2.IMWRITE_JPEG_SAMPLING_FACTOR_420,
        "422": cv2.IMWRITE_JPEG_SAMPLING_FACTOR_422,
        "444": cv2.IMWRITE_JPEG_SAMPLING_FACTOR_444,
    }
    for name, factor in samplings.items():
        ok, jpg = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 90, cv2.IMWRITE_JPEG_SAMPLING_FACTOR, factor])
        assert ok
        decoded = cv2.cvtColor(cv2.imdecode(jpg, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        save(f"mjpeg-{name}", "mjpeg", width, height, 0, jpg.tobytes(), decoded)
        if name == "422":
            bare = without_huffman_tables(jpg.tobytes())
            assert len(bare) < len(jpg.tobytes())
            save("mjpeg-uvc", "mjpeg", width, height, 0, bare, decoded)
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    ok, jpg = cv2.imencode(".jpg", grey, [cv2.IMWRITE_JPEG_QUALITY, 90])
    assert ok
    decoded = cv2.imdecode(jpg, cv2.IMREAD_GRAYSCALE)
    save("mjpeg-grey", "mjpeg", width, height, 0, jpg.tobytes(), np.repeat(decoded[:, :, None], 3, axis=2))

    with open(os.path.join(out, "cases.txt"), "w") as f:
        f.write("\n".join(cases) + "\n")


if __name__ == "__main__":
    main()
