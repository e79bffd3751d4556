"""Export a fusion-v1 checkpoint to the engine's weight file (docs/weight-format.md), and goldens.

    /usr/bin/python3 tools/export_weights.py CHECKPOINT OUT.fwt [--dtype f32|f16]
        [--golden GOLDEN.bin [--golden-cases N] [--seed S]] [--calibrate CACHE ... [--calibrate-pairs N]]
        [--translation-prior [CACHE ...] [--prior-strides K ...] [--prior-uniform-mix 0.02]]

Steps: load the checkpoint (tools/fusionpy/model.py format), eval mode; fold every camera BatchNorm (and the
laser BatchNorms of a `laser_batchnorm` model, after folding a `laser_difference_gain` input
reparametrisation into laser.conv1) into its
conv in float64 (w' = w * g / sqrt(var + eps), b' = beta - mean * g / sqrt(var + eps)); permute the
columns of the first Linear of each sensor from PyTorch's channel-major flatten to the engine's
channel-innermost order (laser: l*C + c; camera: (h*W + w)*C + c); cast to the file dtype; write

    [header 512 B][tensor table, 96 B per tensor][zero pad][tensor data, each 64-aligned]

with the CRC-32 (zlib) of bytes [16, file_size) at offset 12. Non-finite weights are refused.

--calibrate measures, for --precision int8, the range of each camera conv output that feeds another
conv (camera_activation_ranges, docs/weight-format.md) on real frames of training caches, through the
same float64 forward as the golden reference; without it those 16 header floats stay 0.

--translation-prior stores the translation-label prior of the model's training pairs (fusionpy/
label_prior.py) as head_translation.log_prior, with the header's translation_prior = 1, for the
engine's flat-prior decoding; without it the file decodes soft. With no CACHE, the caches and strides
the checkpoint records it trained on (train.py's run record; through a BatchNorm re-estimation to
the checkpoint it came from); --prior-strides overrides the strides. A checkpoint that carries its own
"translation_log_prior" (tools/extend_heads.py's extended heads) stores that one when no CACHE is named.

--golden writes fixed random inputs (seeded numpy PCG64: scans uniform in [0, 80) m with ~10 % of
bins zeroed, images uniform random uint8 HWC RGB) and the reference logits, stored as f32. The
reference is computed in float64 from the tensors exactly as written to the file (folded, permuted,
rounded to f32 or f16, then widened to f64), with activations channel-innermost like the engine; so
with --dtype f16 the golden reflects the f16-rounded weights. It is also checked against the
original unfolded PyTorch model run in float64 (model.double()): for f32 the two must agree to about
1e-6 relative, which verifies the folding and the column permutation.
"""

import argparse
import struct
import sys
import zlib

import numpy as np
import torch
import torch.nn.functional as F

from fusionpy import errors, label_prior, safe_checkpoint, training_data as td, weight_layout
from fusionpy.weight_layout import ENTRY, HEADER
from fusionpy.model import (CAMERA_LAYER_NAMES, LASER_LAYER_NAMES, LEAKY_SLOPE, MODEL_KIND_CODES, FusionV1,
                            ModelConfig, model_from_checkpoint)

MAGIC = b"FUSIONWT"
FORMAT_VERSION = weight_layout.CONSTANTS["format_version"]   # the layout: include/fusion/model/weight_layout.def
HEADER_SIZE = weight_layout.CONSTANTS["header_bytes"]
ENTRY_SIZE = weight_layout.CONSTANTS["entry_bytes"]
ALIGN = weight_layout.CONSTANTS["alignment"]
DTYPES = {"f32": (1, np.dtype("<f4")), "f16": (2, np.dtype("<f2"))}

LOG_PRIOR = "head_translation.log_prior"   # weight format 3 (--translation-prior)

GOLDEN_MAGIC = b"FUSIONGD"
GOLDEN_VERSION = 1
GOLDEN_HEADER_SIZE = 36


def align_up(n: int, a: int = ALIGN) -> int:
    return (n + a - 1) // a * a


def fail(msg: str) -> None:
    errors.fail("export_weights", msg)


def check_finite(where: str, name: str, t: np.ndarray) -> None:
    bad = ~np.isfinite(t)
    if bad.any():
        first = np.unravel_index(int(np.argmax(bad)), t.shape)
        fail(f"{where}: tensor {name} has {int(bad.sum())} non-finite value(s) "
             f"(expected all finite; first at index {tuple(int(i) for i in first)}: {t[first]})")


# ---- folded, permuted tensors (float64) ---------------------------------------------------------

def engine_tensors(model: FusionV1, where: str) -> list:
    """[(name, float64 array)] in the file's layout, in the order of weight-format.md's table."""
    cfg, kind = model.cfg, model.kind
    sd = {k: v.detach().to(torch.float64).numpy() for k, v in model.state_dict().items()
          if v.is_floating_point()}
    for k, v in sd.items():
        check_finite(where, k, v)
    out = []
    if kind in ("fusion", "laser"):
        for i, name in enumerate(LASER_LAYER_NAMES, 1):
            w, b = sd[f"laser.{name}.weight"], sd[f"laser.{name}.bias"]        # [out, in, k], [out]
            if i == 1 and cfg.laser_difference_gain > 0:   # W [a, G (b - a)] = (W0 - G W1) a + G W1 b
                g = cfg.laser_difference_gain
                w = np.stack((w[:, 0] - g * w[:, 1], g * w[:, 1]), axis=1)
            if cfg.laser_batchnorm:                # BatchNorm1d(conv(x)) = conv'(x): fold it in
                bn = f"laser.bn{i}"
                mean, var = sd[f"{bn}.running_mean"], sd[f"{bn}.running_var"]
                gamma, beta = sd[f"{bn}.weight"], sd[f"{bn}.bias"]
                if (var < 0).any():
                    fail(f"{where}: {bn}.running_var: expected >= 0, found {var.min()}")
                s = gamma / np.sqrt(var + getattr(model.laser, f"bn{i}").eps)  # [out]
                w, b = w * s[:, None, None], beta + (b - mean) * s
            out.append((f"laser.{name}.weight", w))
            out.append((f"laser.{name}.bias", b))
        c, l = cfg.laser_convs[-1][0], cfg.laser_lengths()[-1]
        w = sd["laser.fc.weight"]                                              # [F, C*L] (c*L + l)
        w = w.reshape(w.shape[0], c, l).transpose(0, 2, 1).reshape(w.shape[0], l * c)  # l*C + c
        out.append(("laser.fc.weight", np.ascontiguousarray(w)))
        out.append(("laser.fc.bias", sd["laser.fc.bias"]))
    if kind in ("fusion", "camera"):
        for name in CAMERA_LAYER_NAMES:
            block = getattr(model.camera, name)
            w = sd[f"camera.{name}.conv.weight"]                               # [out, in, k, k]
            mean, var = sd[f"camera.{name}.bn.running_mean"], sd[f"camera.{name}.bn.running_var"]
            gamma, beta = sd[f"camera.{name}.bn.weight"], sd[f"camera.{name}.bn.bias"]
            if (var < 0).any():
                fail(f"{where}: camera.{name}.bn.running_var: expected >= 0, found {var.min()}")
            s = gamma / np.sqrt(var + block.bn.eps)                            # [out]
            out.append((f"camera.{name}.weight", w * s[:, None, None, None]))
            out.append((f"camera.{name}.bias", beta - mean * s))
        c = cfg.camera_convs[-1][0]
        h, wd = cfg.camera_sizes()[-1]
        w = sd["camera.fc.weight"]                                     # [F, C*H*W] (c*H*W + h*W + w)
        w = w.reshape(w.shape[0], c, h, wd).transpose(0, 2, 3, 1).reshape(w.shape[0], h * wd * c)
        out.append(("camera.fc.weight", np.ascontiguousarray(w)))     # (h*W + w)*C + c
        out.append(("camera.fc.bias", sd["camera.fc.bias"]))
    for head in ("head_rotation", "head_translation"):
        for fc in ("fc1", "fc2"):
            out.append((f"{head}.{fc}.weight", sd[f"{head}.{fc}.weight"]))   # [out, in]
            out.append((f"{head}.{fc}.bias", sd[f"{head}.{fc}.bias"]))       # [out]
    for name, t in out:
        check_finite(where, name + " (after folding)", t)
    return out


# ---- the weight file ------------------------------------------------------------------------------

def pack_header(cfg: ModelConfig, kind: str, tensor_count: int, data_offset: int, ranges=None,
                translation_prior: bool = False) -> bytearray:
    """The header (weight_layout.def's fields); checksum and file_size are filled in later.
    ranges: the 16 camera_activation_ranges of --calibrate, or None (not calibrated: zeros);
    translation_prior: the tensors include head_translation.log_prior."""
    h = bytearray(HEADER_SIZE)
    laser = kind in ("fusion", "laser")
    camera = kind in ("fusion", "camera")
    put = lambda name, v: weight_layout.pack(h, HEADER[name], v)  # noqa: E731
    put("magic", MAGIC)
    put("format_version", FORMAT_VERSION)
    put("model_kind", MODEL_KIND_CODES[kind])
    put("tensor_count", tensor_count)
    put("table_offset", HEADER_SIZE)
    put("data_offset", data_offset)
    if laser:
        for name in ("laser_channels", "laser_length", "laser_features", "laser_scale"):
            put(name, getattr(cfg, name))
        put("laser_conv_count", len(cfg.laser_convs))
        put("laser_convs", [v for row in cfg.laser_convs for v in row])
    if camera:
        for name in ("camera_channels", "camera_height", "camera_width", "camera_features",
                     "camera_mean", "camera_std"):
            put(name, getattr(cfg, name))
        put("camera_conv_count", len(cfg.camera_convs))
        put("camera_convs", [v for row in cfg.camera_convs for v in row])
        if ranges is not None:
            put("camera_activation_ranges", ranges)
    for name in ("head_hidden", "rotation_classes", "rotation_lo", "rotation_width",
                 "translation_classes", "translation_lo", "translation_width"):
        put(name, getattr(cfg, name))
    put("translation_prior", 1 if translation_prior else 0)
    return h


def build_file(cfg: ModelConfig, kind: str, tensors: list, ranges=None) -> bytes:
    """tensors: [(name, array of the file dtype)] -> the complete file; ranges as pack_header."""
    n = len(tensors)
    data_offset = align_up(HEADER_SIZE + ENTRY_SIZE * n)
    table = bytearray(ENTRY_SIZE * n)
    blobs = []
    offset = data_offset
    for i, (name, t) in enumerate(tensors):
        raw = name.encode("ascii")
        if len(raw) >= ENTRY["name"].count or not all(0x20 <= b < 0x7f for b in raw):
            fail(f"tensor name {name!r}: expected at most {ENTRY['name'].count - 1} printable ASCII characters")
        code = {np.dtype("<f4"): 1, np.dtype("<f2"): 2}[t.dtype]
        if not 1 <= t.ndim <= ENTRY["dims"].count:
            fail(f"tensor {name}: expected 1-{ENTRY['dims'].count} dims, found {t.ndim}")
        blob = np.ascontiguousarray(t).tobytes()
        for field, v in (("name", raw), ("dtype", code), ("ndim", t.ndim),
                         ("dims", list(t.shape) + [0] * (ENTRY["dims"].count - t.ndim)),
                         ("offset", offset), ("nbytes", len(blob))):
            weight_layout.pack(table, ENTRY[field], v, ENTRY_SIZE * i)
        blobs.append((offset, blob))
        offset = align_up(offset + len(blob))
    file_size = blobs[-1][0] + len(blobs[-1][1])          # no padding after the last tensor
    buf = bytearray(file_size)
    buf[0:HEADER_SIZE] = pack_header(cfg, kind, n, data_offset, ranges,
                                     any(name == LOG_PRIOR for name, _ in tensors))
    buf[HEADER_SIZE:HEADER_SIZE + len(table)] = table
    for off, blob in blobs:
        buf[off:off + len(blob)] = blob
    weight_layout.pack(buf, HEADER["file_size"], file_size)
    crc_from = HEADER["checksum"].end                     # the CRC covers everything after itself
    weight_layout.pack(buf, HEADER["checksum"], zlib.crc32(bytes(buf[crc_from:])) & 0xFFFFFFFF)
    return bytes(buf)


# ---- golden cases -----------------------------------------------------------------------------------

def golden_inputs(cfg: ModelConfig, kind: str, cases: int, seed: int):
    """scans [N, 2, L] f32 metres (or None), images [N, 2, H, W, 3] uint8 RGB (or None)."""
    rng = np.random.default_rng(seed)
    scans = images = None
    if kind in ("fusion", "laser"):
        scans = rng.uniform(0.0, 80.0, size=(cases, 2, cfg.laser_length)).astype(np.float32)
        scans[rng.random(scans.shape) < 0.1] = 0.0                 # empty bins
    if kind in ("fusion", "camera"):
        images = rng.integers(0, 256, size=(cases, 2, cfg.camera_height, cfg.camera_width, 3),
                              dtype=np.uint8)
    return scans, images


def golden_inputs_from_cache(cfg: ModelConfig, kind: str, cases: int, cache_dir: str):
    """The same layout from real pre-processed frames: `cases` pairs evenly spaced over a `fusion
    prep` cache (the frames the engine sees on a sequence)."""
    need_s, need_i = kind in ("fusion", "laser"), kind in ("fusion", "camera")
    try:
        cache = td.open_cache(cache_dir, need_s, need_i, cfg)
    except td.CacheError as e:
        fail(str(e))
    n = len(cache.pairs)
    if n == 0:
        fail(f"--golden-cache {cache_dir}: expected frame pairs, found none")
    rows = np.linspace(0, n - 1, min(cases, n)).round().astype(np.int64)
    scans = np.stack([cache.scans[i:i + 2] for i in rows]).astype(np.float32) if need_s else None
    images = np.stack([cache.images[i:i + 2] for i in rows]).astype(np.uint8) if need_i else None
    return scans, images


def model_inputs(scans, images):
    """Golden layout -> model layout, float64: [N, 2, L] and [N, 6, H, W] (prev RGB, curr RGB)."""
    s = None if scans is None else torch.from_numpy(scans.astype(np.float64))
    im = None
    if images is not None:
        n, _, h, w, _ = images.shape
        im = torch.from_numpy(images.astype(np.float64)).permute(0, 1, 4, 2, 3).reshape(n, 6, h, w)
    return s, im


def f32(x) -> float:
    """A header constant as the engine reads it (stored as f32)."""
    return float(np.float32(x))


def reference_forward(cfg: ModelConfig, kind: str, t: dict, scans, images):
    """float64 forward from the file's tensors (folded, permuted), channel-innermost flattens.

    t: name -> float64 torch tensor. scans [N, 2, L] m, images [N, 6, H, W] 0..255.
    Returns (rotation_logits [N, K_r-1], translation_logits [N, K_t-1]), float64.
    """
    feats = []
    if kind in ("fusion", "camera"):
        groups = cfg.camera_channels // 3
        mean = torch.tensor([f32(v) for v in cfg.camera_mean] * groups, dtype=torch.float64)
        std = torch.tensor([f32(v) for v in cfg.camera_std] * groups, dtype=torch.float64)
        x = (images / 255.0 - mean.view(1, -1, 1, 1)) / std.view(1, -1, 1, 1)   # [N, C, H, W]
        for name, (_, _, s, p) in zip(CAMERA_LAYER_NAMES, cfg.camera_convs):
            x = F.leaky_relu(F.conv2d(x, t[f"camera.{name}.weight"], t[f"camera.{name}.bias"],
                                      stride=s, padding=p), LEAKY_SLOPE)
        x = x.permute(0, 2, 3, 1).reshape(x.shape[0], -1)                       # [N, H*W*C] NHWC
        feats.append(F.relu(F.linear(x, t["camera.fc.weight"], t["camera.fc.bias"])))
    if kind in ("fusion", "laser"):
        x = scans * f32(cfg.laser_scale)                                        # [N, C, L]
        for name, (_, _, s, p, pool) in zip(LASER_LAYER_NAMES, cfg.laser_convs):
            x = F.relu(F.conv1d(x, t[f"laser.{name}.weight"], t[f"laser.{name}.bias"],
                                stride=s, padding=p))
            if pool > 0:
                x = F.avg_pool1d(x, pool, pool)
        x = x.permute(0, 2, 1).reshape(x.shape[0], -1)                          # [N, L*C] NLC
        feats.append(F.relu(F.linear(x, t["laser.fc.weight"], t["laser.fc.bias"])))
    f = torch.cat(feats, dim=1)                                                 # camera first
    outs = []
    for head in ("head_rotation", "head_translation"):
        hdn = F.relu(F.linear(f, t[f"{head}.fc1.weight"], t[f"{head}.fc1.bias"]))
        outs.append(F.linear(hdn, t[f"{head}.fc2.weight"], t[f"{head}.fc2.bias"]))
    return outs[0], outs[1]


CALIBRATION_QUANTILE = 1e-4   # each range: the 0.01 % and 99.99 % quantiles of a layer's outputs


def calibration_images(cfg: ModelConfig, caches: list, pairs: int):
    """`pairs` image pairs evenly spaced over the pairs of the given `fusion prep` caches, in the
    golden layout [N, 2, H, W, 3] u8."""
    opened = []
    for d in caches:
        try:
            opened.append(td.open_cache(d, False, True, cfg))
        except td.CacheError as e:
            fail(f"--calibrate: {e}")
    sizes = [len(c.pairs) for c in opened]
    total = sum(sizes)
    if total == 0:
        fail(f"--calibrate {' '.join(caches)}: expected frame pairs with images, found none")
    rows = np.linspace(0, total - 1, min(pairs, total)).round().astype(np.int64)
    out, starts = [], np.cumsum([0] + sizes)
    for r in rows:
        k = int(np.searchsorted(starts, r, side="right") - 1)
        i = int(r - starts[k])
        out.append(opened[k].images[i:i + 2])
    return np.stack(out).astype(np.uint8)


def camera_activation_ranges(cfg: ModelConfig, t: dict, images) -> list:
    """The 16 camera_activation_ranges (weight_layout.def): [lo, hi] of the outputs of conv1 ..
    conv5_1, from the float64 reference forward of the file's tensors on `images` (golden layout),
    one pair at a time: per pair the CALIBRATION_QUANTILE quantiles, over the pairs the widest."""
    groups = cfg.camera_channels // 3
    mean = torch.tensor([f32(v) for v in cfg.camera_mean] * groups, dtype=torch.float64).view(1, -1, 1, 1)
    std = torch.tensor([f32(v) for v in cfg.camera_std] * groups, dtype=torch.float64).view(1, -1, 1, 1)
    count = len(cfg.camera_convs) - 1
    lo, hi = [0.0] * count, [0.0] * count
    for pair in images:
        _, im = model_inputs(None, pair[None])
        x = (im / 255.0 - mean) / std
        for i, (name, (_, _, s, p)) in enumerate(zip(CAMERA_LAYER_NAMES[:count], cfg.camera_convs)):
            x = F.leaky_relu(F.conv2d(x, t[f"camera.{name}.weight"], t[f"camera.{name}.bias"], stride=s, padding=p),
                             LEAKY_SLOPE)
            v = x.numpy().ravel()
            q_lo, q_hi = np.quantile(v, [CALIBRATION_QUANTILE, 1.0 - CALIBRATION_QUANTILE])
            lo[i], hi[i] = min(lo[i], float(q_lo)), max(hi[i], float(q_hi))
    ranges = []
    for i in range(count):
        if not hi[i] > 0:
            fail(f"--calibrate: camera.{CAMERA_LAYER_NAMES[i]}: expected some positive outputs on the calibration "
                 f"frames, found none (a dead layer?)")
        ranges += [f32(lo[i]), f32(hi[i])]
    return ranges


def write_golden(path: str, cfg: ModelConfig, kind: str, scans, images, rot, trans) -> int:
    n = rot.shape[0]
    L = cfg.laser_length if scans is not None else 0
    H = cfg.camera_height if images is not None else 0
    W = cfg.camera_width if images is not None else 0
    parts = [struct.pack("<8sIIIIIII", GOLDEN_MAGIC, GOLDEN_VERSION, n, L, H, W,
                         rot.shape[1], trans.shape[1])]
    for i in range(n):
        if scans is not None:
            parts.append(scans[i].astype("<f4").tobytes())       # scan_prev[L], scan_curr[L]
        if images is not None:
            parts.append(images[i].tobytes())                    # image_prev[H][W][3], image_curr
        parts.append(rot[i].astype("<f4").tobytes())
        parts.append(trans[i].astype("<f4").tobytes())
    blob = b"".join(parts)
    with open(path, "wb") as fh:
        fh.write(blob)
    return len(blob)


# ---- main ----------------------------------------------------------------------------------------------

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("out", help="output weight file (.fwt)")
    ap.add_argument("--dtype", choices=sorted(DTYPES), default="f32")
    ap.add_argument("--golden", help="also write a golden file here")
    ap.add_argument("--golden-cases", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0, help="seed of the golden inputs")
    ap.add_argument("--golden-cache", metavar="DIR",
                    help="take the golden inputs from this `fusion prep` cache (evenly spaced pairs) "
                         "instead of random ones")
    ap.add_argument("--calibrate", nargs="+", metavar="CACHE",
                    help="measure the camera activation ranges of --precision int8 on these `fusion prep` "
                         "caches (training frames with images) and store them in the file")
    ap.add_argument("--calibrate-pairs", type=int, default=64,
                    help="image pairs, evenly spaced over the caches (default 64)")
    ap.add_argument("--translation-prior", nargs="*", metavar="CACHE",
                    help="store the translation-label prior of the model's training pairs for flat-prior "
                         "decoding: of these `fusion prep` caches, or (none given) of the caches the "
                         "checkpoint records it trained on")
    ap.add_argument("--prior-strides", type=int, nargs="+", default=None, metavar="K",
                    help="the frame strides the model trained at (default: the checkpoint's record, "
                         "or 1 2 with caches named)")
    ap.add_argument("--prior-uniform-mix", type=float, default=label_prior.UNIFORM_MIX,
                    help=f"weight of the uniform distribution mixed into the prior (default {label_prior.UNIFORM_MIX})")
    args = ap.parse_args()
    torch.set_num_threads(1)

    try:
        checkpoint = safe_checkpoint.load(args.checkpoint)
        model = model_from_checkpoint(checkpoint, args.checkpoint).eval()
    except ValueError as e:              # safe_checkpoint.CheckpointError, or a bad config/state dict
        sys.exit(f"export_weights: {e}")
    cfg, kind = model.cfg, model.kind
    _, np_dtype = DTYPES[args.dtype]

    tensors64 = engine_tensors(model, args.checkpoint)
    tensors = []
    for name, t in tensors64:
        with np.errstate(over="ignore"):
            c = t.astype(np_dtype)
        bad = ~np.isfinite(c)
        if bad.any():
            fail(f"{args.checkpoint}: tensor {name} does not fit {args.dtype}: {int(bad.sum())} "
                 f"value(s) overflow (largest magnitude {np.abs(t).max():.6g})")
        tensors.append((name, c))
    ranges = None
    if args.calibrate:
        if kind == "laser":
            fail("--calibrate: a laser model has no camera convolutions to calibrate")
        if args.calibrate_pairs <= 0:
            fail(f"--calibrate-pairs: expected > 0, found {args.calibrate_pairs}")
        images = calibration_images(cfg, args.calibrate, args.calibrate_pairs)
        t64 = {name: torch.from_numpy(c.astype(np.float64)) for name, c in tensors}
        with torch.no_grad():
            ranges = camera_activation_ranges(cfg, t64, images)
        print("  int8 calibration on " + str(len(images)) + " pairs: " +
              ", ".join(f"{n} [{ranges[2 * i]:.3g}, {ranges[2 * i + 1]:.3g}]"
                        for i, n in enumerate(CAMERA_LAYER_NAMES[:len(ranges) // 2])))
    carried = checkpoint.get("translation_log_prior") if args.translation_prior == [] else None
    if carried is not None:
        log_p = np.asarray(carried, np.float64)
        if log_p.shape != (cfg.translation_classes,) or not np.isfinite(log_p).all():
            fail(f"{args.checkpoint}: translation_log_prior: expected {cfg.translation_classes} finite values, "
                 f"found {log_p.shape[0] if log_p.ndim == 1 else log_p.shape}")
        tensors.append((LOG_PRIOR, log_p.astype(np_dtype)))
        print("  translation prior: the checkpoint's translation_log_prior (tools/extend_heads.py)")
    elif args.translation_prior is not None:
        try:
            paths, strides = ((args.translation_prior, [1, 2]) if args.translation_prior
                              else label_prior.training_record(args.checkpoint))
            strides = args.prior_strides or strides
            caches = td.open_caches(paths, False, False, cfg)
            counts = label_prior.label_histogram(caches, strides, cfg.translation_lo, cfg.translation_width,
                                                 cfg.translation_classes, "translation")
            log_p = label_prior.log_prior(counts, args.prior_uniform_mix)
        except ValueError as e:          # training_data.CacheError, or a bad stride or mix
            fail(f"--translation-prior: {e}")
        tensors.append((LOG_PRIOR, log_p.astype(np_dtype)))
        mean = float(np.exp(log_p) @ (cfg.translation_lo + (np.arange(len(log_p)) + 0.5) * cfg.translation_width))
        print(f"  translation prior: {int(counts.sum())} pairs of {len(caches)} caches at strides "
              f"{' '.join(map(str, strides))}, mean {mean:.3f} m, uniform mix {args.prior_uniform_mix}")
    blob = build_file(cfg, kind, tensors, ranges)
    with open(args.out, "wb") as fh:
        fh.write(blob)
    n_values = sum(t.size for _, t in tensors)
    print(f"{args.out}: fusion-v1 {kind}, {args.dtype}, {len(tensors)} tensors, {n_values} values, "
          f"{len(blob)} bytes, crc32 {struct.unpack_from('<I', blob, 12)[0]:08x}")

    if args.golden:
        if args.golden_cases <= 0:
            fail(f"--golden-cases: expected > 0, found {args.golden_cases}")
        if kind in ("fusion", "laser") and cfg.laser_channels != 2:
            fail(f"golden: the format stores 2 scans per case; laser_channels is {cfg.laser_channels}")
        if kind in ("fusion", "camera") and cfg.camera_channels != 6:
            fail(f"golden: the format stores 2 RGB images per case; camera_channels is "
                 f"{cfg.camera_channels}")
        if args.golden_cache:
            scans, images = golden_inputs_from_cache(cfg, kind, args.golden_cases, args.golden_cache)
        else:
            scans, images = golden_inputs(cfg, kind, args.golden_cases, args.seed)
        s64, im64 = model_inputs(scans, images)
        # The exported values, widened back to float64: exactly what the engine computes with.
        t64 = {name: torch.from_numpy(c.astype(np.float64)) for name, c in tensors}
        with torch.no_grad():
            rot, trans = reference_forward(cfg, kind, t64, s64, im64)
            ref_rot, ref_trans = model.double()(s64, im64)      # unfolded PyTorch model, float64
        scale = max(float(ref_rot.abs().max()), float(ref_trans.abs().max()), 1.0)
        diff = max(float((rot - ref_rot).abs().max()), float((trans - ref_trans).abs().max()))
        print(f"  golden reference vs unfolded model.double(): max |diff| {diff:.3g} "
              f"(max |logit| {scale:.3g})")
        if args.dtype == "f32" and diff > 1e-5 * scale:
            fail(f"golden: the exported f32 tensors disagree with the PyTorch model "
                 f"(max |diff| {diff:.3g}, expected <= {1e-5 * scale:.3g}): folding or permutation bug")
        size = write_golden(args.golden, cfg, kind, scans, images, rot.numpy(), trans.numpy())
        print(f"{args.golden}: {args.golden_cases} cases, seed {args.seed}, {size} bytes; "
              f"rotation logits std {float(rot.std()):.3g}, translation logits std "
              f"{float(trans.std()):.3g}, {float((rot > 0).double().mean()) * 100:.0f} % / "
              f"{float((trans > 0).double().mean()) * 100:.0f} % positive")


if __name__ == "__main__":
    main()
