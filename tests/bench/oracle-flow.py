#!/usr/bin/python3
"""How far parke's registration is from the best smooth warp of the same keyframe.

The oracle: dense optical flow (OpenCV's DIS, finest scale) from each source frame to
the keyframe's source frame, blurred by a Gaussian of sigma px (a smooth warp, no
new texture), and the keyframe remapped by it.  Beside it, parke's decoded frames.
The excess of parke's squared error over the sigma-8 oracle is split by bands of rows,
which says where registration loses.  Prints one Markdown section (make bench).

usage: oracle-flow.py SOURCE DECODED.y4m KEYFRAME [--seconds S] [--step N] [--name NAME]
"""
import argparse
import subprocess
import sys

import cv2
import numpy as np


def gray_frames(path, seconds, w, h):
    """Luma planes of a video through ffmpeg (any container).  yuv420p, not gray:
    ffmpeg's gray is full range and would rescale the samples ffmpeg's psnr compares."""
    cmd = ["ffmpeg", "-nostdin", "-loglevel", "error", "-i", path, "-t", str(seconds),
           "-f", "rawvideo", "-pix_fmt", "yuv420p", "-"]
    n = w * h
    with subprocess.Popen(cmd, stdout=subprocess.PIPE) as p:
        while True:
            b = p.stdout.read(n + 2 * ((w + 1) // 2) * ((h + 1) // 2))
            if len(b) < n:
                break
            yield np.frombuffer(b[:n], np.uint8).reshape(h, w)


def probe_size(path):
    out = subprocess.run(["ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries",
                          "stream=width,height", "-of", "csv=p=0", path],
                         capture_output=True, text=True, check=True).stdout
    w, h = out.strip().split("\n")[0].split(",")[:2]
    return int(w), int(h)


def psnr(mse):
    return 10 * np.log10(255.0 ** 2 / mse)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("source")
    ap.add_argument("decoded")
    ap.add_argument("keyframe", type=int)
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--step", type=int, default=10, help="every Nth frame")
    ap.add_argument("--name", help="the clip's name in the table (default: SOURCE's)")
    a = ap.parse_args()

    w, h = probe_size(a.source)
    dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST)
    dis.setFinestScale(0)
    dis.setPatchSize(8)
    dis.setPatchStride(2)
    dis.setGradientDescentIterations(25)
    dis.setVariationalRefinementIterations(5)
    gx, gy = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    sigmas = (0, 4, 8)
    sse = {s: np.zeros((h, w)) for s in sigmas}
    sse_dec = np.zeros((h, w))
    key = None
    n = 0
    pairs = zip(gray_frames(a.source, a.seconds, w, h), gray_frames(a.decoded, a.seconds, w, h))
    held = []
    for i, (src, dec) in enumerate(pairs):
        if i == a.keyframe:
            key = src.copy()
        if i % a.step == 0:
            held.append((i, src.copy(), dec.copy()))
    if key is None:
        sys.exit("oracle-flow: the keyframe %d is past the clip" % a.keyframe)
    for i, src, dec in held:
        flow = dis.calc(src, key, None)
        s32 = src.astype(np.float32)
        for s in sigmas:
            f = flow if s == 0 else cv2.GaussianBlur(flow, (0, 0), s)
            pred = cv2.remap(key, gx + f[..., 0], gy + f[..., 1], cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_REPLICATE)
            sse[s] += (pred.astype(np.float32) - s32) ** 2
        sse_dec += (dec.astype(np.float32) - s32) ** 2
        n += 1
    name = a.name or a.source.rsplit("/", 1)[-1]
    print("## Registration against an optical-flow oracle (oracle-flow.py)\n")
    print("%s, first %g s, every %dth frame (%d frames), keyframe = source frame %d. Oracle: "
          "OpenCV DIS flow (finest scale, patch 8, stride 2) from each source frame to the "
          "keyframe's, blurred by a Gaussian of sigma px, the keyframe's *source* frame "
          "remapped by it: the best a smooth warp of one keyframe does, with no new texture. "
          "Y-PSNR from the summed SSE.\n" % (name, a.seconds, a.step, n, a.keyframe))
    print("| warp of the keyframe | Y-PSNR dB |\n|---|---:|")
    print("| parke (the decoded frames) | %.2f |" % psnr(sse_dec.mean() / n))
    for s in sigmas:
        print("| oracle flow, sigma %d px | %.2f |" % (s, psnr(sse[s].mean() / n)))
    excess = sse_dec - sse[8]
    band = max(16, (h // 9 + 15) // 16 * 16)
    print("\nWhere parke's squared error exceeds the sigma-8 oracle's, by rows "
          "(share of the whole-frame excess; MSE of each band):\n")
    print("| rows | share of excess | parke MSE | oracle MSE |\n|---|---:|---:|---:|")
    total = excess.sum()
    for y in range(0, h, band):
        sl = slice(y, min(h, y + band))
        print("| %d-%d | %.1f %% | %.1f | %.1f |" % (y, min(h, y + band) - 1, 100 * excess[sl].sum() / total,
                                                  sse_dec[sl].mean() / n, sse[8][sl].mean() / n))


if __name__ == "__main__":
    main()
