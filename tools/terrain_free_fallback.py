"""The frames of a terrain-free cache whose scan did not split into its three rings, from the layer cache.

    /usr/bin/python3 tools/terrain_free_fallback.py TF_CACHE LAYER_CACHE

TF_CACHE is `fusion prep --scan terrain-free --layer 1 --unusable-frames empty` of a three-ring sequence (`fusion sim
--layer-neighbours-only`: the laser nearest 0° and its two neighbours), LAYER_CACHE the one-ring
cache of the same world and trajectory (tools/make_kitti_split.sh's FUSION_SCAN=terrain-free makes
the first beside the second). The pre-processing finds a scan's rings at its azimuth wrap-arounds
(docs/data.md §2); where a ring has no return, or rings so sparse that they do not wrap, it finds
fewer than three, ring 1 is then another laser or none, and the frame's terrain-free layer is not
the middle laser's; and a scan whose rings merge into a mixed or a cropped one is written without
a layer (prep --unusable-frames empty: layer -1). Those frames get LAYER_CACHE's layer instead (scans.f32 and frames.bin rows):
a scan without a ring on each side of the layer has nothing to tell terrain by, and its
terrain-free layer is the layer, as the Odometer computes it. The two caches must hold the same
frames (count, times, poses, pairs, byte for byte). meta.json records the count in
laser.frames_from_layer_cache. Running it again changes nothing.
"""
import json
import os
import sys

import numpy as np

FRAME_DTYPE = np.dtype([("layer", "<i4"), ("rings", "<u4"), ("points", "<u4"), ("bins_filled", "<u4"),
                        ("layer_elevation_deg", "<f4")])
BINS = 3601
RINGS = 3


def fail(msg: str) -> None:
    print(f"terrain_free_fallback: {msg}", file=sys.stderr)
    sys.exit(1)


def meta_of(cache: str) -> dict:
    path = os.path.join(cache, "meta.json")
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, ValueError) as e:
        fail(f"{path}: expected the meta.json of a `fusion prep` cache, found an error: {e}")


def read(cache: str, name: str, dtype) -> np.ndarray:
    path = os.path.join(cache, name)
    if not os.path.isfile(path):
        fail(f"{path}: file missing (expected it beside {os.path.join(cache, 'meta.json')})")
    return np.fromfile(path, dtype)


def main() -> None:
    if len(sys.argv) != 3:
        fail("usage: terrain_free_fallback.py TF_CACHE LAYER_CACHE")
    tf, layer = sys.argv[1], sys.argv[2]
    tf_meta, layer_meta = meta_of(tf), meta_of(layer)
    tf_laser, layer_laser = tf_meta.get("laser", {}), layer_meta.get("laser", {})
    if tf_laser.get("scan") != "terrain_free" or tf_laser.get("layer") != 1:
        fail(f"{os.path.join(tf, 'meta.json')}: field laser: expected scan \"terrain_free\" and layer 1 "
             f"(fusion prep --scan terrain-free --layer 1), found scan {tf_laser.get('scan')!r}, layer {tf_laser.get('layer')!r}")
    if layer_laser.get("scan", "layer") != "layer":
        fail(f"{os.path.join(layer, 'meta.json')}: field laser.scan: expected \"layer\", found {layer_laser.get('scan')!r}")
    n = tf_meta.get("frames")
    if n != layer_meta.get("frames"):
        fail(f"{os.path.join(layer, 'meta.json')}: field frames: expected {n} (as {tf}), found {layer_meta.get('frames')}")
    for name in ("times.f64", "poses.f64", "pairs.bin"):
        a, b = (os.path.join(c, name) for c in (tf, layer))
        if os.path.isfile(a) != os.path.isfile(b) or (os.path.isfile(a) and
                                                       not np.array_equal(np.fromfile(a, "u1"), np.fromfile(b, "u1"))):
            fail(f"{b}: expected the same bytes as {a} (the same world and trajectory), found them different")
    tf_scans = read(tf, "scans.f32", "<f4").reshape(-1, BINS)
    layer_scans = read(layer, "scans.f32", "<f4").reshape(-1, BINS)
    tf_frames, layer_frames = read(tf, "frames.bin", FRAME_DTYPE), read(layer, "frames.bin", FRAME_DTYPE)
    for what, a in (("scans.f32", tf_scans), ("frames.bin", tf_frames)):
        if len(a) != n:
            fail(f"{os.path.join(tf, what)}: expected {n} frames, found {len(a)}")
    for what, a in (("scans.f32", layer_scans), ("frames.bin", layer_frames)):
        if len(a) != n:
            fail(f"{os.path.join(layer, what)}: expected {n} frames, found {len(a)}")
    # Frames already taken from the layer cache are those rows exactly: running again finds them so.
    taken = np.flatnonzero((tf_frames["rings"] != RINGS) | (tf_frames["layer"] != 1))
    tf_scans[taken] = layer_scans[taken]
    tf_frames[taken] = layer_frames[taken]
    for name, a in (("scans.f32", tf_scans), ("frames.bin", tf_frames)):
        tmp = os.path.join(tf, name + ".tmp")
        a.tofile(tmp)
        os.replace(tmp, os.path.join(tf, name))
    tf_laser["frames_from_layer_cache"] = int(taken.size)
    # Counted from frames.bin, as prep counts them: the taken frames' layers are the layer cache's.
    used = np.unique(tf_frames["layer"][tf_frames["layer"] >= 0], return_counts=True)
    tf_laser["layers_used"] = {str(int(k)): int(v) for k, v in zip(*used)}
    tf_laser["frames_without_layer"] = int((tf_frames["layer"] < 0).sum())
    tmp = os.path.join(tf, "meta.json.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(tf_meta, fh, indent=2)
        fh.write("\n")
    os.replace(tmp, os.path.join(tf, "meta.json"))
    print(f"{tf}: {taken.size} of {n} frames without their three rings or their layer, the layer from {layer}")


if __name__ == "__main__":
    main()
