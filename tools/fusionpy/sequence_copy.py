"""Copies of KITTI-format sequences for the measurement tools (drop_frames.py, damage_scans.py):
files hard-linked where the file system allows it, copied otherwise, so that a copy of a long
sequence costs no disk until a file of it is rewritten (unlink it first: it is the source's)."""
import os
import shutil


def link_or_copy(src: str, dst: str) -> None:
    try:
        os.link(src, dst)
    except OSError:
        shutil.copyfile(src, dst)


def copy_sequence(src_root: str, sequence: str, out_root: str) -> str:
    """SRC_ROOT/sequences/NN and SRC_ROOT/poses/NN.txt (if any) under OUT_ROOT; returns the new
    sequence folder."""
    dst = os.path.join(out_root, "sequences", sequence)
    shutil.copytree(os.path.join(src_root, "sequences", sequence), dst, copy_function=link_or_copy)
    poses = os.path.join(src_root, "poses", sequence + ".txt")
    if os.path.exists(poses):
        os.makedirs(os.path.join(out_root, "poses"))
        shutil.copyfile(poses, os.path.join(out_root, "poses", sequence + ".txt"))
    return dst
