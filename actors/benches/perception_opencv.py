#!/usr/bin/env python3
"""OpenCV's DIS optical flow on the frames `perception.rs` (beside this file) writes, for its
side-by-side table: per preset, ms per frame (one thread, grayscale conversion included, as
ours) and the endpoint error against the renderer's true flow on moving pixels.

Usage: perception_opencv.py [--passes=N] DIR SCENE...   (DIR/SCENE/frames.u8: N x 480 x 640 x 3 rgb8;
DIR/SCENE/truth.f32: N x 480 x 640 x 3 float32 little-endian (dx, dy, moving 0/1), the flow at
each pixel of frame k from frame k-1, current minus previous position). The timing runs N
times over all frames (default 1) and the pass with the lowest median is reported. Prints a
line `# opencv VERSION` and then one line per preset and scene:
`opencv-PRESET SCENE FRAMES MEDIAN_MS P90_MS EPE EPE_FAST`.
"""
import sys
import time

import cv2
import numpy as np

W, H = 640, 480
PRESETS = [
    ("ultrafast", cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST),
    ("fast", cv2.DISOPTICAL_FLOW_PRESET_FAST),
]


def one_pass(preset, frames, truth):
    """Times one pass over the frames; the endpoint errors when `truth` is given."""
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
            if truth is not None:
                t = truth[k]
                moving = t[..., 2] > 0.5
                d = np.hypot(-back[..., 0] - t[..., 0], -back[..., 1] - t[..., 1])
                err += float(d[moving].sum())
                n += int(moving.sum())
                fast = (t[..., 0] ** 2 + t[..., 1] ** 2 > 1.0) & moving
                err_fast += float(d[fast].sum())
                n_fast += int(fast.sum())
        prev = gray
    times.sort()
    return times, err / max(n, 1), err_fast / max(n_fast, 1)


def run(directory, scene, passes):
    frames = np.fromfile(f"{directory}/{scene}/frames.u8", dtype=np.uint8).reshape(-1, H, W, 3)
    truth = np.fromfile(f"{directory}/{scene}/truth.f32", dtype="<f4").reshape(-1, H, W, 3)
    for name, preset in PRESETS:
        # The endpoint errors once (the error loop is not timed), then the timing passes.
        _, epe, epe_fast = one_pass(preset, frames, truth)
        best = None
        for _ in range(passes):
            times, _, _ = one_pass(preset, frames, None)
            med = times[len(times) // 2]
            p90 = times[round((len(times) - 1) * 0.9)]
            if best is None or med < best[0]:
                best = (med, p90, len(times))
        med, p90, count = best
        print(f"opencv-{name} {scene} {count} {med:.3f} {p90:.3f} {epe:.4f} {epe_fast:.4f}",
              flush=True)


def main():
    args = sys.argv[1:]
    passes = 1
    if args and args[0].startswith("--passes="):
        passes = max(1, int(args.pop(0).split("=", 1)[1]))
    if len(args) < 2:
        sys.exit(__doc__)
    cv2.setNumThreads(1)
    print(f"# opencv {cv2.__version__}", flush=True)
    for scene in args[1:]:
        run(args[0], scene, passes)


if __name__ == "__main__":
    main()
