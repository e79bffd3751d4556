"""A KITTI-format sequence with frames dropped, as a sensor link that loses frames delivers it.

    python3 tools/drop_frames.py SRC_ROOT NN OUT_ROOT --every K [--first F]

Copies SRC_ROOT/sequences/NN (velodyne/, image_2/, calib.txt, times.txt) and SRC_ROOT/poses/NN.txt
to OUT_ROOT, leaving out every K-th frame from frame F on (frames F, F + K, F + 2K, ...; frame 0 is
always kept). The kept frames are renumbered 000000, 000001, ... and keep their own timestamps and
poses, so a pair across a dropped frame is 0.2 s and two frames' motion apart at 10 Hz: what
OdometerConfig::max_missing_frames estimates (docs/embedding.md). Files are hard-linked where the
file system allows it, copied otherwise. Standard library only.
"""
import argparse
import os
import shutil

from fusionpy import errors
from fusionpy.sequence_copy import link_or_copy


def fail(msg: str) -> None:
    errors.fail("drop_frames", msg)


def read_lines(path: str) -> list:
    try:
        with open(path) as f:
            return [line for line in f.read().splitlines() if line.strip()]
    except OSError as e:
        fail(f"{path}: cannot read ({e.strerror})")


def write_lines(path: str, lines: list) -> None:
    try:
        with open(path, "w") as f:
            f.write("".join(line + "\n" for line in lines))
    except OSError as e:
        fail(f"{path}: cannot write ({e.strerror})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("src_root", help="root holding sequences/NN and poses/NN.txt (fusion sim --out)")
    ap.add_argument("sequence", help="sequence number, two digits")
    ap.add_argument("out_root", help="where the new sequences/NN and poses/NN.txt go (must not exist)")
    ap.add_argument("--every", type=int, required=True, help="drop every K-th frame (K >= 2)")
    ap.add_argument("--first", type=int, default=None, help="the first frame dropped (default K - 1)")
    a = ap.parse_args()
    if a.every < 2:
        fail(f"--every: expected an integer >= 2 (1 would drop every frame), found {a.every}")
    first = a.every - 1 if a.first is None else a.first
    if first < 1:
        fail(f"--first: expected a frame >= 1 (frame 0 starts the sequence), found {first}")
    src = os.path.join(a.src_root, "sequences", a.sequence)
    times = read_lines(os.path.join(src, "times.txt"))
    poses_path = os.path.join(a.src_root, "poses", a.sequence + ".txt")
    poses = read_lines(poses_path) if os.path.exists(poses_path) else None
    if poses is not None and len(poses) != len(times):
        fail(f"{poses_path}: expected {len(times)} poses (one per line of times.txt), found {len(poses)}")
    if os.path.exists(a.out_root):
        fail(f"{a.out_root}: expected a new folder, found one that exists (nothing is overwritten)")
    keep = [i for i in range(len(times)) if i < first or (i - first) % a.every != 0]
    dst = os.path.join(a.out_root, "sequences", a.sequence)
    os.makedirs(dst)
    for sub, ext in (("velodyne", ".bin"), ("image_2", ".png")):
        folder = os.path.join(src, sub)
        if not os.path.isdir(folder):
            continue
        os.makedirs(os.path.join(dst, sub))
        for n, i in enumerate(keep):
            f = os.path.join(folder, f"{i:06d}{ext}")
            if not os.path.exists(f):
                fail(f"{f}: expected frame {i} of {len(times)} (times.txt), found no file")
            link_or_copy(f, os.path.join(dst, sub, f"{n:06d}{ext}"))
    if os.path.exists(os.path.join(src, "calib.txt")):
        shutil.copyfile(os.path.join(src, "calib.txt"), os.path.join(dst, "calib.txt"))
    write_lines(os.path.join(dst, "times.txt"), [times[i] for i in keep])
    if poses is not None:
        os.makedirs(os.path.join(a.out_root, "poses"))
        write_lines(os.path.join(a.out_root, "poses", a.sequence + ".txt"), [poses[i] for i in keep])
    print(f"{a.out_root}: {len(keep)} of {len(times)} frames kept (every {a.every}-th dropped from frame {first})")


if __name__ == "__main__":
    main()
