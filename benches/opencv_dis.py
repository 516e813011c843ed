#!/usr/bin/env python3
"""OpenCV's DIS optical flow on the frames `actors/benches/perception.rs` writes, for the
side-by-side table: per preset, ms per frame (single thread, grayscale conversion included, as
ours) and the endpoint error against the renderer's true flow on moving pixels.

Usage: opencv_dis.py DIR SCENE...   (DIR/SCENE/frames.u8: N x 480 x 640 x 3 rgb8;
DIR/SCENE/truth.f32: N x 480 x 640 x 3 float32 little-endian (dx, dy, moving 0/1), the flow at
each pixel of frame k from frame k-1, current minus previous position). Prints one line per
preset and scene: `opencv-PRESET SCENE FRAMES MEDIAN_MS P90_MS EPE EPE_FAST`.
"""
import sys
import time

import cv2
import numpy as np

W, H = 640, 480
PRESETS = [("ultrafast", cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST), ("fast", cv2.DISOPTICAL_FLOW_PRESET_FAST)]


def run(directory, scene):
    frames = np.fromfile(f"{directory}/{scene}/frames.u8", dtype=np.uint8).reshape(-1, H, W, 3)
    truth = np.fromfile(f"{directory}/{scene}/truth.f32", dtype="<f4").reshape(-1, H, W, 3)
    for name, preset in PRESETS:
        dis = cv2.DISOpticalFlow_create(preset)
        times, err, n, err_fast, n_fast = [], 0.0, 0, 0.0, 0
        prev = None
        for k in range(len(frames)):
            t0 = time.perf_counter()
            gray = cv2.cvtColor(frames[k], cv2.COLOR_RGB2GRAY)
            if prev is not None:
                # Flow on the current frame's pixels towards the previous one; ours (and the
                # truth) is current minus previous position: the negative.
                back = dis.calc(gray, prev, None)
                times.append((time.perf_counter() - t0) * 1e3)
                t = truth[k]
                moving = t[..., 2] > 0.5
                d = np.hypot(-back[..., 0] - t[..., 0], -back[..., 1] - t[..., 1])[moving]
                err += float(d.sum())
                n += int(d.size)
                fast = (t[..., 0] ** 2 + t[..., 1] ** 2 > 1.0) & moving
                df = np.hypot(-back[..., 0] - t[..., 0], -back[..., 1] - t[..., 1])[fast]
                err_fast += float(df.sum())
                n_fast += int(df.size)
            prev = gray
        times.sort()
        med = times[len(times) // 2]
        p90 = times[round((len(times) - 1) * 0.9)]
        print(f"opencv-{name} {scene} {len(times)} {med:.3f} {p90:.3f} "
              f"{err / max(n, 1):.4f} {err_fast / max(n_fast, 1):.4f}", flush=True)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    cv2.setNumThreads(1)
    for scene in sys.argv[2:]:
        run(sys.argv[1], scene)


if __name__ == "__main__":
    main()
