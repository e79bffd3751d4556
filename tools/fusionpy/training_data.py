"""Reading `fusion prep` training caches (docs/data.md §5) for tools/train.py (fusionpy.training_data).

A cache folder holds raw little-endian arrays described by its meta.json: scans.f32 [N][3601],
images.u8 [N][128][416][3] RGB, pairs.bin [N-1] records (delta_d <f8, delta_theta <f8,
translation_class <u4, rotation_class <u4) for frames (i, i+1). pairs.bin, the poses and the scans
(14 kB a frame) are read into memory; the images (160 kB a frame) are np.memmap'ed. `open_cache` checks the meta.json against the files (format,
version, dtypes, shapes, byte sizes, N vs N-1) and raises CacheError naming the file, the field, what
was expected and what was found. A cache prepared for other class bins than the model's gets its
classes again from the stored true motion (delta_d, delta_theta), by the same rule as `fusion prep`.

`PairSet` is the deterministic loader: a list of (cache, frame, stride) indices, batches gathered by
memmap slicing in the calling thread (no worker processes). Without augmentation pair i gives
    scans  [2, 3601]       float32 m, [scans[i], scans[i+1]]
    images [6, 128, 416]   uint8 -> float on the device, [RGB of images[i], RGB of images[i+1]] (CHW)
and the ordinal classes of pairs.bin; the model normalises the raw inputs itself. Under torchrun,
`batches(..., rank, world)` gives each rank its contiguous slice of every global batch (shard_slice).

Augmentation (training only, `PairSet.augment(strides, mirror)`):
  strides  pairs (i, i + k) for each k >= 1 given (k = 1 is the recording's rate, 2 doubles the
           motion; 0, a frame paired with itself, is refused: it teaches a model that two
           identical scans mean a stop, while real stops give two scans with independent noise,
           which the simulated drives' stops provide); their motion comes from the cache's poses (docs/spec.md §2: delta_d =
           hypot(t.x, t.z), delta_theta = atan2(R[0][2], R[2][2]) of P_i^-1 P_(i+k)) and their classes
           from docs/spec.md §6 (clamped), so one place is seen with several motions and cannot be
           memorised as one speed;
  mirror   with probability 1/2 per pair (seeded by seed and epoch), the world mirrored left-right:
           both scans reversed (bin b -> 3600 - b, azimuth a -> -a), both images flipped
           horizontally, delta_theta -> -delta_theta, delta_d unchanged.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from typing import List, Optional, Sequence

import numpy as np

from .ordinal import classes_from_values

CACHE_FORMAT = "fusion-v1 training cache"
CACHE_VERSION = 1
LASER_BINS = 3601
IMAGE_HEIGHT, IMAGE_WIDTH = 128, 416
PAIR_DTYPE = np.dtype([("delta_d", "<f8"), ("delta_theta", "<f8"),
                       ("translation_class", "<u4"), ("rotation_class", "<u4")])
FRAME_DTYPE = np.dtype([("layer", "<i4"), ("rings", "<u4"), ("points", "<u4"),
                        ("bins_filled", "<u4"), ("layer_elevation_deg", "<f4")])


class CacheError(ValueError):
    """A training cache that cannot be used; the message names file, field, expected and found."""


def _dtype_of(spec, where: str) -> np.dtype:
    try:
        if isinstance(spec, list):
            return np.dtype([tuple(f) for f in spec])
        return np.dtype(spec)
    except (TypeError, ValueError) as e:
        raise CacheError(f"{where}: expected a numpy dtype, found {spec!r} ({e})") from None


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))


@dataclass
class Cache:
    """One opened cache folder."""
    path: str
    name: str
    frames: int
    pairs: np.ndarray                    # [N-1] PAIR_DTYPE, in memory
    scans: Optional[np.memmap]           # [N, 3601] <f4 or None
    images: Optional[np.memmap]          # [N, 128, 416, 3] u1 or None
    frames_without_layer: int = 0
    poses: Optional[np.ndarray] = None   # [N, 3, 4] <f8 (camera 0 of frame i in frame 0), when present
    scan: str = "layer"                  # what scans holds: "layer" or "terrain_free" (fusion prep --scan)


def open_cache(path: str, need_scans: bool, need_images: bool, cfg=None) -> Cache:
    """Open and check one cache folder. cfg: a model.ModelConfig whose class bins and input sizes
    the cache must match (None skips those checks)."""
    if not os.path.isdir(path):
        raise CacheError(f"{path}: expected a `fusion prep` cache folder, found "
                         f"{'a file' if os.path.exists(path) else 'nothing'}")
    meta_path = os.path.join(path, "meta.json")
    if not os.path.isfile(meta_path):
        raise CacheError(f"{meta_path}: file missing (expected the meta.json that `fusion prep` writes "
                         f"last; a folder without it is an incomplete cache)")
    try:
        with open(meta_path, "r", encoding="utf-8") as fh:
            meta = json.load(fh)
    except (OSError, ValueError) as e:
        raise CacheError(f"{meta_path}: expected valid JSON, found an error: {e}") from None
    if not isinstance(meta, dict):
        raise CacheError(f"{meta_path}: expected a JSON object, found {type(meta).__name__}")

    def field(obj, key, where, kind=None):
        if not isinstance(obj, dict) or key not in obj:
            raise CacheError(f"{meta_path}: field {where}: expected present, found missing")
        v = obj[key]
        if kind is not None and not isinstance(v, kind):
            raise CacheError(f"{meta_path}: field {where}: expected {kind.__name__ if isinstance(kind, type) else kind}, "
                             f"found {v!r}")
        return v

    fmt = field(meta, "format", "format", str)
    if fmt != CACHE_FORMAT:
        raise CacheError(f"{meta_path}: field format: expected {CACHE_FORMAT!r}, found {fmt!r}")
    version = field(meta, "version", "version", int)
    if version != CACHE_VERSION:
        raise CacheError(f"{meta_path}: field version: expected {CACHE_VERSION}, found {version}")
    order = meta.get("byte_order", "little")
    if order != "little":
        raise CacheError(f"{meta_path}: field byte_order: expected 'little', found {order!r}")
    n = field(meta, "frames", "frames", int)
    if n < 2:
        raise CacheError(f"{meta_path}: field frames: expected >= 2 (one pair needs two frames), found {n}")
    arrays = field(meta, "arrays", "arrays", dict)

    def array(key: str, dtype: np.dtype, shape: tuple, in_memory: bool = False):
        where = f"arrays.{key}"
        if key not in arrays:
            raise CacheError(f"{meta_path}: field {where}: expected present, found missing")
        spec = arrays[key]
        fname = field(spec, "file", where + ".file", str)
        found_dtype = _dtype_of(field(spec, "dtype", where + ".dtype"), f"{meta_path}: field {where}.dtype")
        if found_dtype != dtype:
            show = lambda t: t.str if t.names is None else t.descr  # noqa: E731
            raise CacheError(f"{meta_path}: field {where}.dtype: expected {show(dtype)}, found {show(found_dtype)}")
        found_shape = tuple(field(spec, "shape", where + ".shape", list))
        if found_shape != shape:
            raise CacheError(f"{meta_path}: field {where}.shape: expected {list(shape)} "
                             f"(frames = {n}), found {list(found_shape)}")
        fpath = os.path.join(path, fname)
        if not os.path.isfile(fpath):
            raise CacheError(f"{fpath}: file missing (named by {meta_path} field {where}.file)")
        want = int(np.prod(shape)) * dtype.itemsize
        got = os.path.getsize(fpath)
        if got != want:
            raise CacheError(f"{fpath}: size: expected {want} bytes ({list(shape)} x {dtype.itemsize} B, "
                             f"as {meta_path} says), found {got} bytes")
        if in_memory:
            return np.fromfile(fpath, dtype=dtype).reshape(shape)
        return np.memmap(fpath, mode="r", dtype=dtype, shape=shape)

    if "pairs" not in arrays:
        raise CacheError(f"{meta_path}: field arrays.pairs: expected present (pairs.bin, written when the "
                         f"sequence has poses), found missing: the cache has no ground truth to train on")
    n_pairs = field(meta, "pairs", "pairs", int)
    if n_pairs != n - 1:
        raise CacheError(f"{meta_path}: field pairs: expected frames - 1 = {n - 1}, found {n_pairs}")
    pairs = array("pairs", PAIR_DTYPE, (n - 1,), in_memory=True)

    scans = images = None
    if need_scans:
        if "scans" not in arrays:
            raise CacheError(f"{meta_path}: field arrays.scans: expected present (the laser model needs "
                             f"scans.f32), found missing: the sequence had no velodyne/")
        scans = array("scans", np.dtype("<f4"), (n, LASER_BINS), in_memory=True)   # 14 kB a frame
    if need_images:
        if "images" not in arrays:
            raise CacheError(f"{meta_path}: field arrays.images: expected present (the camera model needs "
                             f"images.u8), found missing: the sequence had no image_2/")
        images = array("images", np.dtype("u1"), (n, IMAGE_HEIGHT, IMAGE_WIDTH, 3))

    if cfg is not None:
        if need_scans and cfg.laser_length != LASER_BINS:
            raise CacheError(f"{meta_path}: arrays.scans: the model expects laser_length "
                             f"{cfg.laser_length}, the cache has {LASER_BINS} bins")
        if need_images and (cfg.camera_height, cfg.camera_width) != (IMAGE_HEIGHT, IMAGE_WIDTH):
            raise CacheError(f"{meta_path}: arrays.images: the model expects {cfg.camera_width}x"
                             f"{cfg.camera_height} images, the cache has {IMAGE_WIDTH}x{IMAGE_HEIGHT}")
        classes = field(meta, "classes", "classes", dict)
        for head, k, lo, width in (("translation", cfg.translation_classes, cfg.translation_lo,
                                    cfg.translation_width),
                                   ("rotation", cfg.rotation_classes, cfg.rotation_lo, cfg.rotation_width)):
            b = field(classes, head, f"classes.{head}", dict)
            found = (field(b, "classes", f"classes.{head}.classes"), field(b, "lo", f"classes.{head}.lo"),
                     field(b, "width", f"classes.{head}.width"))
            if not isinstance(found[0], int) or found[0] < 2 or not math.isfinite(float(found[1])) or \
                    not (math.isfinite(float(found[2])) and float(found[2]) > 0):
                raise CacheError(f"{meta_path}: field classes.{head}: expected classes >= 2, a finite lo and a "
                                 f"width > 0, found (classes {found[0]}, lo {found[1]!r}, width {found[2]!r})")
            if found[0] != k or not _close(float(found[1]), lo) or not _close(float(found[2]), width):
                # Bins other than the model's (a cache prepared for the paper's heads, a model with
                # wide ones): the classes again from the stored true motion (f8), by prep's rule
                # (docs/spec.md §6), so that any head trains on any cache.
                column = "delta_d" if head == "translation" else "delta_theta"
                pairs = pairs.copy()
                pairs[f"{head}_class"] = classes_from_values(pairs[column], lo, width, k)
        for col, k in (("translation_class", cfg.translation_classes), ("rotation_class", cfg.rotation_classes)):
            bad = np.flatnonzero(pairs[col] >= k)
            if bad.size:
                raise CacheError(f"{os.path.join(path, arrays['pairs']['file'])}: record {int(bad[0])} "
                                 f"field {col}: expected < {k}, found {int(pairs[col][bad[0]])}")
    bad = np.flatnonzero(~np.isfinite(pairs["delta_d"]) | ~np.isfinite(pairs["delta_theta"]))
    if bad.size:
        raise CacheError(f"{os.path.join(path, arrays['pairs']['file'])}: record {int(bad[0])}: expected "
                         f"finite delta_d and delta_theta, found {pairs[bad[0]]}")
    laser = meta.get("laser", {}) if isinstance(meta.get("laser"), dict) else {}
    poses = array("poses", np.dtype("<f8"), (n, 3, 4), in_memory=True) if "poses" in arrays else None
    scan = laser.get("scan", "layer")  # caches written before the field held the layer
    if scan not in ("layer", "terrain_free"):
        raise CacheError(f"{meta_path}: field laser.scan: expected \"layer\" or \"terrain_free\", found {scan!r}")
    return Cache(path=path, name=str(meta.get("name", os.path.basename(os.path.normpath(path)))),
                 frames=n, pairs=pairs, scans=scans, images=images,
                 frames_without_layer=int(laser.get("frames_without_layer", 0) or 0), poses=poses, scan=scan)


def planar_motions(poses: np.ndarray, first: np.ndarray, stride: int):
    """(delta_d, delta_theta) of P_i^-1 P_(i+stride) for each i in `first` (docs/spec.md §2)."""
    a, b = poses[first], poses[first + stride]
    ra, rb = a[:, :, :3], b[:, :, :3]
    rel_r = np.einsum("nji,njk->nik", ra, rb)                               # Ra^T Rb
    rel_t = np.einsum("nji,nj->ni", ra, b[:, :, 3] - a[:, :, 3])            # Ra^T (tb - ta)
    return np.hypot(rel_t[:, 0], rel_t[:, 2]), np.arctan2(rel_r[:, 0, 2], rel_r[:, 2, 2])


def open_caches(paths: Sequence[str], need_scans: bool, need_images: bool, cfg=None) -> List[Cache]:
    return [open_cache(p, need_scans, need_images, cfg) for p in paths]


class PairSet:
    """The pairs of several caches as one indexable set; `batch(rows)` gathers by memmap slicing."""

    def __init__(self, caches: List[Cache], need_scans: bool, need_images: bool):
        self.caches = caches
        self.need_scans, self.need_images = need_scans, need_images
        ci = [np.full(len(c.pairs), k, dtype=np.int64) for k, c in enumerate(caches)]
        pi = [np.arange(len(c.pairs), dtype=np.int64) for c in caches]
        self.cache_index = np.concatenate(ci) if ci else np.zeros(0, np.int64)
        self.pair_index = np.concatenate(pi) if pi else np.zeros(0, np.int64)   # first frame i
        self.stride = np.ones(len(self.cache_index), np.int64)                 # second frame i + stride
        n = len(self.cache_index)
        self.delta_d = np.concatenate([c.pairs["delta_d"] for c in caches]) if n else np.zeros(0)
        self.delta_theta = np.concatenate([c.pairs["delta_theta"] for c in caches]) if n else np.zeros(0)
        self.translation_class = np.concatenate([c.pairs["translation_class"] for c in caches]).astype(np.int64) if n else np.zeros(0, np.int64)
        self.rotation_class = np.concatenate([c.pairs["rotation_class"] for c in caches]).astype(np.int64) if n else np.zeros(0, np.int64)
        self.rows = np.arange(n, dtype=np.int64)   # the (sub)set in use
        self.mirror = False
        self.rotation_bins = None                  # (lo, width, classes), set by augment()

    def __len__(self) -> int:
        return len(self.rows)

    def augment(self, strides: Sequence[int], mirror: bool, cfg) -> None:
        """Pairs (i, i + k) for every k in `strides` (replacing the k = 1 set), and mirroring; see
        the module docstring. Needs the caches' poses."""
        ci, pi, st, dd, dt = [], [], [], [], []
        for k, c in enumerate(self.caches):
            if c.poses is None:
                raise CacheError(f"{c.path}: arrays.poses: expected present for stride augmentation, found missing")
            for stride in strides:
                if stride == 0:
                    raise CacheError(f"{c.path}: stride 0: expected >= 1; a pair of one frame with itself "
                                     f"teaches the model that 'identical inputs' means 'standing still', "
                                     f"which real stops (two scans with independent noise) never show; "
                                     f"stationary pairs come from the stops of the drives")
                if stride < 1 or stride >= c.frames:
                    raise CacheError(f"{c.path}: stride {stride}: expected 1 <= stride < frames ({c.frames})")
                first = np.arange(c.frames - stride, dtype=np.int64)
                d, th = planar_motions(c.poses, first, stride)
                ci.append(np.full(len(first), k, np.int64))
                pi.append(first)
                st.append(np.full(len(first), stride, np.int64))
                dd.append(d)
                dt.append(th)
        self.cache_index, self.pair_index, self.stride = np.concatenate(ci), np.concatenate(pi), np.concatenate(st)
        self.delta_d, self.delta_theta = np.concatenate(dd), np.concatenate(dt)
        self.translation_class = classes_from_values(self.delta_d, cfg.translation_lo, cfg.translation_width,
                                                     cfg.translation_classes)
        self.rotation_bins = (cfg.rotation_lo, cfg.rotation_width, cfg.rotation_classes)
        self.rotation_class = classes_from_values(self.delta_theta, *self.rotation_bins)
        self.rows = np.arange(len(self.cache_index), dtype=np.int64)
        self.mirror = mirror

    def subsample_random(self, count: int, seed: int) -> None:
        """Keep `count` pairs drawn without replacement (seeded), in their original order."""
        if 0 < count < len(self.rows):
            rng = np.random.default_rng([seed, 0x5EED])
            self.rows = np.sort(rng.choice(self.rows, size=count, replace=False))

    def subsample_even(self, count: int) -> None:
        """Keep `count` evenly spaced pairs (validation)."""
        if 0 < count < len(self.rows):
            self.rows = self.rows[np.linspace(0, len(self.rows) - 1, count).round().astype(np.int64)]

    def epoch_size(self, epoch_pairs: int = 0) -> int:
        return epoch_pairs if epoch_pairs > 0 else len(self.rows)

    def order(self, shuffle: bool, seed: int, epoch: int, epoch_pairs: int = 0) -> np.ndarray:
        """Positions into self.rows for one epoch. epoch_pairs 0: one pass, shuffled by (seed, epoch).
        epoch_pairs P > 0: pairs [(epoch - 1) P, epoch P) of an endless stream of passes, pass c
        shuffled by (seed, c): every pair once per pass whatever P, and the order depends only on
        (seed, epoch, P)."""
        n = len(self.rows)
        if not shuffle:
            return np.arange(n)
        if epoch_pairs <= 0:
            return np.random.default_rng([seed, epoch]).permutation(n)
        g = np.arange((epoch - 1) * epoch_pairs, epoch * epoch_pairs, dtype=np.int64)
        out = np.empty(len(g), np.int64)
        for c in np.unique(g // n):
            at = (g // n) == c
            out[at] = np.random.default_rng([seed, 0xC7C1E, int(c)]).permutation(n)[g[at] % n]
        return out

    def batch(self, positions: np.ndarray, mirror: Optional[np.ndarray] = None) -> dict:
        """scans [B, 2, 3601] f32 | None, images [B, 2, 128, 416, 3] u8 | None (HWC, converted on
        the device), classes and true deltas [B]. mirror [B] bool: mirror those pairs."""
        rows = self.rows[positions]
        b = len(rows)
        scans = np.empty((b, 2, LASER_BINS), np.float32) if self.need_scans else None
        images = np.empty((b, 2, IMAGE_HEIGHT, IMAGE_WIDTH, 3), np.uint8) if self.need_images else None
        for j, r in enumerate(rows):
            c = self.caches[self.cache_index[r]]
            i, k = int(self.pair_index[r]), int(self.stride[r])
            if scans is not None:
                scans[j, 0], scans[j, 1] = c.scans[i], c.scans[i + k]
            if images is not None:
                images[j, 0], images[j, 1] = c.images[i], c.images[i + k]
        dtheta = self.delta_theta[rows].copy()
        rclass = self.rotation_class[rows].copy()
        if mirror is not None and mirror.any():
            if scans is not None:
                scans[mirror] = scans[mirror][:, :, ::-1]
            if images is not None:
                images[mirror] = images[mirror][:, :, :, ::-1]
            dtheta[mirror] = -dtheta[mirror]
            if self.rotation_bins is None:
                raise CacheError("mirror: expected augment() to have set the rotation bins")
            rclass[mirror] = classes_from_values(dtheta[mirror], *self.rotation_bins)
        return {"scans": scans, "images": images,
                "translation_class": self.translation_class[rows].copy(), "rotation_class": rclass,
                "delta_d": self.delta_d[rows].copy(), "delta_theta": dtheta}

    def batches(self, batch_size: int, shuffle: bool, seed: int, epoch: int, epoch_pairs: int = 0,
                rank: int = 0, world: int = 1):
        """The epoch's global batches of `batch_size` pairs (the last one shorter) in `order`, with
        their mirror flips. rank / world (distributed training, the DistributedSampler's job): each
        global batch's contiguous slice shard_slice(len, rank, world) only, which may be empty;
        the world's slices are disjoint and their union, in rank order, is the 1-process batch.
        Every batch dict also gives "global_pairs", the size of the global batch."""
        order = self.order(shuffle, seed, epoch, epoch_pairs)
        flips = (np.random.default_rng([seed, epoch, 0x4D17]).random(len(order)) < 0.5) if self.mirror else None
        for s in range(0, len(order), batch_size):
            pos = order[s:s + batch_size]
            mine = shard_slice(len(pos), rank, world)
            b = self.batch(pos[mine], None if flips is None else flips[s:s + batch_size][mine])
            b["global_pairs"] = len(pos)
            yield b

    def num_batches(self, batch_size: int) -> int:
        return math.ceil(len(self.rows) / batch_size)


def shard_slice(count: int, rank: int, world: int) -> slice:
    """Rank `rank`'s contiguous part of `count` items split over `world` ranks: [count * rank //
    world, count * (rank + 1) // world). Sizes differ by at most one; disjoint, covering, in order."""
    if not 0 <= rank < world:
        raise ValueError(f"shard_slice: expected 0 <= rank < world, found rank {rank}, world {world}")
    return slice(count * rank // world, count * (rank + 1) // world)


def images_to_chw(images_u8, device):
    """[B, 2, H, W, 3] uint8 numpy -> [B, 6, H, W] float32 0..255 on `device` (prev RGB, curr RGB)."""
    import torch
    t = torch.from_numpy(images_u8).to(device, non_blocking=True)
    b, _, h, w, _ = t.shape
    return t.permute(0, 1, 4, 2, 3).reshape(b, 6, h, w).float()
