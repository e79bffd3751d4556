"""Tiny synthetic `fusion prep` training caches for the tools/train.py tests (train_smoke.sh,
train_ddp.sh), written with numpy, no C++ tools: random scans and images, poses integrated from
random planar motions, pairs.bin classes from the paper bins, meta.json with the keys prep writes
(docs/data.md §5).

    /usr/bin/python3 tests/train_caches.py WORK [NAME:FRAMES:SEED ...]

writes WORK/cNAME for each spec; the default, 00:17:1 07:9:2, gives c00 (16 training pairs) and c07
(8 validation pairs).
"""
import json, math, os, sys
import numpy as np

L, H, W = 3601, 128, 416
T_LO, T_W, T_K = 0.0, 0.01, 270
R_LO, R_W, R_K = math.radians(-5.6), math.radians(0.1), 112

def write_cache(d, name, n, seed):
    os.makedirs(d)
    rng = np.random.default_rng(seed)
    scans = rng.uniform(1, 80, (n, L)).astype("<f4")
    scans[rng.random(scans.shape) < 0.45] = 0                       # about half the bins empty
    scans.tofile(f"{d}/scans.f32")
    frames = np.zeros(n, [("layer", "<i4"), ("rings", "<u4"), ("points", "<u4"),
                          ("bins_filled", "<u4"), ("layer_elevation_deg", "<f4")])
    frames["layer"], frames["rings"], frames["points"] = 11, 65, 114000
    frames["bins_filled"] = (scans > 0).sum(1)
    frames["layer_elevation_deg"] = -0.27
    frames.tofile(f"{d}/frames.bin")
    rng.integers(0, 256, (n, H, W, 3), dtype=np.uint8).tofile(f"{d}/images.u8")
    np.arange(n, dtype="<f8").__mul__(0.1).tofile(f"{d}/times.f64")
    dd = rng.uniform(0, 2.7, n - 1)
    dth = np.radians(rng.uniform(-4, 4, n - 1))
    poses = np.zeros((n, 3, 4))
    th = x = z = 0.0
    for i in range(n):                                              # docs/spec.md §7 integration
        if i:
            x += dd[i - 1] * math.sin(th + dth[i - 1] / 2); z += dd[i - 1] * math.cos(th + dth[i - 1] / 2)
            th += dth[i - 1]
        c, s = math.cos(th), math.sin(th)
        poses[i] = [[c, 0, s, x], [0, 1, 0, 0], [-s, 0, c, z]]
    poses.astype("<f8").tofile(f"{d}/poses.f64")
    pairs = np.zeros(n - 1, [("delta_d", "<f8"), ("delta_theta", "<f8"),
                             ("translation_class", "<u4"), ("rotation_class", "<u4")])
    pairs["delta_d"], pairs["delta_theta"] = dd, dth
    pairs["translation_class"] = np.clip(np.floor((dd - T_LO) / T_W), 0, T_K - 1)
    pairs["rotation_class"] = np.clip(np.floor((dth - R_LO) / R_W), 0, R_K - 1)
    pairs.tofile(f"{d}/pairs.bin")
    meta = {
        "format": "fusion-v1 training cache", "version": 1, "sequence": f"/synthetic/sequences/{name}",
        "name": name, "layout": "odometry", "frames": n, "pairs": n - 1, "byte_order": "little",
        "arrays": {
            "scans": {"file": "scans.f32", "dtype": "<f4", "shape": [n, L], "unit": "m"},
            "frames": {"file": "frames.bin", "dtype": [["layer", "<i4"], ["rings", "<u4"], ["points", "<u4"],
                       ["bins_filled", "<u4"], ["layer_elevation_deg", "<f4"]], "shape": [n]},
            "images": {"file": "images.u8", "dtype": "|u1", "shape": [n, H, W, 3], "channels": "RGB"},
            "times": {"file": "times.f64", "dtype": "<f8", "shape": [n], "unit": "s"},
            "poses": {"file": "poses.f64", "dtype": "<f8", "shape": [n, 3, 4]},
            "pairs": {"file": "pairs.bin", "dtype": [["delta_d", "<f8"], ["delta_theta", "<f8"],
                      ["translation_class", "<u4"], ["rotation_class", "<u4"]], "shape": [n - 1],
                      "pair": "frames (i, i + 1)", "units": {"delta_d": "m", "delta_theta": "rad"}}},
        "laser": {"bins": L, "bin_width_deg": 0.1, "layer": "auto", "frames_without_layer": 0,
                  "layers_used": {"11": n}},
        "camera": {"height": H, "width": W, "resize": "area", "source_sizes": {"1241x376": n}},
        "classes": {"source": "paper_config",
                    "translation": {"classes": T_K, "lo": T_LO, "width": T_W, "unit": "m"},
                    "rotation": {"classes": R_K, "lo": R_LO, "width": R_W, "unit": "rad",
                                 "lo_deg": -5.6, "width_deg": 0.1}}}
    with open(f"{d}/meta.json", "w") as fh:
        json.dump(meta, fh, indent=2)


if __name__ == "__main__":
    work = sys.argv[1]
    for spec in sys.argv[2:] or ["00:17:1", "07:9:2"]:
        name, frames, seed = spec.split(":")
        write_cache(f"{work}/c{name}", name, int(frames), int(seed))
