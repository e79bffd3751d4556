"""How the standstill's image test separates standing from moving frames (OdometerConfig::standstill,
docs/embedding.md "Standstill"): for every pair of the `fusion prep` caches given, the change of
the images' 8 x 8 block means (fusion/odometer/image_change.hpp, computed again here) against the
pair's true Δd, and which pairs each candidate threshold takes for a standstill.

    PYTHONPATH=tools /usr/bin/python3 experiments/standstill_thresholds.py CACHE... [--noise SIGMA] [--seed S] [--json OUT]

The frames: standing (true Δd below 0.02 m, edge_report.py's STANDING_M), crawling (0.02-0.1 m) and
moving (0.1 m and more). Per threshold of THRESHOLDS: the share of the standing and of the crawling
frames taken, the number of moving frames taken and the largest true Δd among them. --noise adds
independent Gaussian pixel noise of SIGMA levels to every image before the change (rounded and
clipped to 0..255), as a real camera's would be: the simulator's camera is noiseless.
"""
import argparse
import os

import numpy as np

from fusionpy import errors, json_file
from fusionpy.training_data import CacheError, open_cache

TOOL = "standstill_thresholds"
BLOCK = 8
STANDING_M, CRAWL_M = 0.02, 0.1
THRESHOLDS = (0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)


def block_means(image: np.ndarray) -> np.ndarray:
    """[H][W][3] uint8 -> [ceil(H/8)][ceil(W/8)][3] means (edge blocks over the pixels they hold)."""
    h, w, _ = image.shape
    out = np.empty(((h + BLOCK - 1) // BLOCK, (w + BLOCK - 1) // BLOCK, 3))
    for by in range(out.shape[0]):
        for bx in range(out.shape[1]):
            out[by, bx] = image[by * BLOCK:(by + 1) * BLOCK, bx * BLOCK:(bx + 1) * BLOCK].reshape(-1, 3).mean(axis=0)
    return out


def changes(path: str, noise: float, rng) -> np.ndarray:
    """[N-1][2]: (true Δd, block-mean change) of each pair of one cache."""
    try:
        c = open_cache(path, need_scans=False, need_images=True)
    except CacheError as e:
        errors.fail(TOOL, str(e))

    def means(i):
        x = np.asarray(c.images[i], dtype=np.float64)
        if noise > 0:
            x = np.clip(np.round(x + rng.normal(0.0, noise, x.shape)), 0, 255)
        return block_means(x)
    out, prev = [], means(0)
    for i in range(c.frames - 1):
        cur = means(i + 1)
        out.append((float(c.pairs["delta_d"][i]), float(np.mean(np.abs(cur - prev)))))
        prev = cur
    return np.array(out).reshape(-1, 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("caches", nargs="+")
    ap.add_argument("--noise", type=float, default=0.0, help="pixel noise, levels (default 0: the images as cached)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json")
    a = ap.parse_args()
    if not (a.noise >= 0.0):
        errors.fail(TOOL, f"--noise: expected a standard deviation >= 0 levels, found {a.noise}")
    rng = np.random.default_rng(a.seed)
    o = np.concatenate([changes(p, a.noise, rng) for p in a.caches])
    standing, crawling = o[:, 0] < STANDING_M, (o[:, 0] >= STANDING_M) & (o[:, 0] < CRAWL_M)
    moving = o[:, 0] >= CRAWL_M
    print(f"{len(a.caches)} caches: {standing.sum()} standing, {crawling.sum()} crawling, {moving.sum()} moving pairs"
          f" (noise {a.noise:g} levels)")
    rows = []
    for t in THRESHOLDS:
        taken = o[:, 1] <= t
        row = {"threshold": t, "standing_taken": float(taken[standing].mean()) if standing.any() else None,
               "crawling_taken": float(taken[crawling].mean()) if crawling.any() else None,
               "moving_taken": int((taken & moving).sum()),
               "moving_taken_max_d_m": float(o[taken & moving, 0].max()) if (taken & moving).any() else None}
        rows.append(row)
        print(f"  change <= {t:.2f}: standing {100 * (row['standing_taken'] or 0):.1f} %, crawling "
              f"{100 * (row['crawling_taken'] or 0):.1f} %, moving {row['moving_taken']}")
    if a.json:
        json_file.save(TOOL, a.json, {"caches": [os.path.basename(os.path.normpath(p)) for p in a.caches],
                                      "noise": a.noise, "standing": int(standing.sum()), "crawling": int(crawling.sum()),
                                      "moving": int(moving.sum()), "thresholds": rows})


if __name__ == "__main__":
    main()
