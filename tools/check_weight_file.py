"""Validate a fusion-v1 weight file against docs/weight-format.md and print its header and table.

    /usr/bin/python3 tools/check_weight_file.py FILE.fwt [--golden GOLDEN.bin] [--quiet]

An independent reader (numpy only; it shares no code with tools/fusionpy/model.py or export_weights.py
but the layout itself, include/fusion/model/weight_layout.def through fusionpy.weight_layout), for
cross-checking the C++ reader: every rule of the format is checked (magic, version, CRC-32, sizes,
alignment, reserved bytes, fields that must be zero for the model kind, tensor names, shapes, dtypes,
overlap, finiteness) and each failure names the file, the field, what was expected and what was
found. With --golden it also runs the network itself in float64 from the file's tensors, with
activations channel-innermost as the engine keeps them (NLC, NHWC), on the golden file's inputs,
and compares with its logits. Exit status 0 when the file is valid (and the golden matches).
"""

import argparse
import struct
import sys
import zlib

import numpy as np

from fusionpy import weight_layout
from fusionpy.weight_layout import CONSTANTS, ENTRY, HEADER

HEADER_BYTES, ENTRY_BYTES, ALIGNMENT = (CONSTANTS[k] for k in ("header_bytes", "entry_bytes", "alignment"))
LASER_COUNTS = ("laser_channels", "laser_length", "laser_conv_count", "laser_features")
CAMERA_COUNTS = ("camera_channels", "camera_height", "camera_width", "camera_conv_count", "camera_features")
KINDS = {1: "fusion", 2: "laser", 3: "camera"}
DTYPES = {1: ("f32", np.dtype("<f4")), 2: ("f16", np.dtype("<f2"))}
CAMERA_NAMES = ("conv1", "conv2", "conv3", "conv3_1", "conv4", "conv4_1", "conv5", "conv5_1", "conv6")
LOG_PRIOR_SUM_TOLERANCE = 0.02   # as kLogPriorSumTolerance (include/fusion/model/weight_file.hpp)


class FormatError(Exception):
    pass


class Checker:
    def __init__(self, path: str):
        self.path = path
        self.errors = []

    def error(self, field: str, expected, found) -> None:
        self.errors.append(f"{self.path}: {field}: expected {expected}, found {found}")

    def expect(self, ok: bool, field: str, expected, found) -> bool:
        if not ok:
            self.error(field, expected, found)
        return ok

    def fatal(self, field: str, expected, found):
        self.error(field, expected, found)
        raise FormatError()


def at(name: str) -> str:
    """How errors name a header field: "NAME (offset N)"."""
    return f"{name} (offset {HEADER[name].offset})"


def conv_out(n, k, s, p):
    return (n + 2 * p - k) // s + 1


# ---- header -------------------------------------------------------------------------------------

def parse_header(ck: Checker, data: bytes) -> dict:
    if len(data) < HEADER_BYTES:
        ck.fatal("file size", f">= {HEADER_BYTES} bytes (the header)", f"{len(data)} bytes")
    h = {name: weight_layout.unpack(data, f) for name, f in HEADER.items()}
    h["laser_convs"] = [h["laser_convs"][5 * i:5 * i + 5] for i in range(6)]
    h["camera_convs"] = [h["camera_convs"][4 * i:4 * i + 4] for i in range(9)]
    if h["magic"] != b"FUSIONWT":
        ck.fatal(at("magic"), "b'FUSIONWT'", h["magic"])
    oldest, newest = CONSTANTS["oldest_format_version"], CONSTANTS["format_version"]
    if not oldest <= h["format_version"] <= newest:
        ck.fatal(at("format_version"), f"{oldest}..{newest}", h["format_version"])
    if h["file_size"] != len(data):
        ck.fatal(at("file_size"), f"the actual size {len(data)}", h["file_size"])
    crc_from = HEADER["checksum"].end                 # the CRC covers everything after itself
    crc = zlib.crc32(data[crc_from:]) & 0xFFFFFFFF
    ck.expect(h["checksum"] == crc, at("checksum"), f"CRC-32 of [{crc_from}, {len(data)}) = {crc:08x}",
              f"{h['checksum']:08x}")
    if h["model_kind"] not in KINDS:
        ck.fatal(at("model_kind"), "1 (fusion), 2 (laser) or 3 (camera)", h["model_kind"])
    kind = KINDS[h["model_kind"]]
    h["kind"] = kind
    n = h["tensor_count"]
    ck.expect(h["table_offset"] == HEADER_BYTES, at("table_offset"), HEADER_BYTES, h["table_offset"])
    table_end = HEADER_BYTES + ENTRY_BYTES * n
    ck.expect(h["data_offset"] % ALIGNMENT == 0, at("data_offset"), f"a multiple of {ALIGNMENT}",
              h["data_offset"])
    if not ck.expect(table_end <= h["data_offset"] <= len(data), at("data_offset"),
                     f"in [{HEADER_BYTES} + {ENTRY_BYTES} * {n} = {table_end}, file_size {len(data)}]",
                     h["data_offset"]):
        raise FormatError()
    for lo, hi in weight_layout.reserved_ranges():
        if any(data[lo:hi]):
            ck.error(f"reserved bytes [{lo}, {hi})", "all zero", data[lo:hi].hex())
    ar = HEADER["camera_activation_ranges"]
    if h["format_version"] < 2 and any(data[ar.offset:ar.end]):  # reserved in version 1
        ck.error(f"reserved bytes [{ar.offset}, {ar.end}) (format_version 1 has no camera_activation_ranges)",
                 "all zero", data[ar.offset:ar.end].hex())
    tp = HEADER["translation_prior"]
    if h["format_version"] < 3 and any(data[tp.offset:tp.end]):  # reserved in versions 1 and 2
        ck.error(f"reserved bytes [{tp.offset}, {tp.end}) (format_version {h['format_version']} has no translation_prior)",
                 "all zero", data[tp.offset:tp.end].hex())
    ck.expect(h["translation_prior"] in (0, 1), at("translation_prior"),
              "0 (soft decoding) or 1 (the file holds head_translation.log_prior)", h["translation_prior"])
    if any(data[table_end:h["data_offset"]]):
        ck.error(f"padding [{table_end}, {h['data_offset']})", "all zero", "non-zero bytes")

    laser, camera = kind in ("fusion", "laser"), kind in ("fusion", "camera")
    for names, present in ((LASER_COUNTS, laser), (CAMERA_COUNTS, camera)):
        for name in names:
            if present:
                ck.expect(h[name] > 0, at(name), "> 0", h[name])
            else:
                ck.expect(h[name] == 0, at(name), f"0 in a {kind} model", h[name])
    lc, cc = HEADER["laser_convs"], HEADER["camera_convs"]
    if laser:
        ck.expect(h["laser_conv_count"] == 6, at("laser_conv_count"), 6, h["laser_conv_count"])
        ck.expect(np.isfinite(h["laser_scale"]) and h["laser_scale"] > 0, at("laser_scale"),
                  "finite and > 0", h["laser_scale"])
        for i, row in enumerate(h["laser_convs"]):
            ck.expect(min(row[:3]) > 0, f"laser conv table row {i + 1} (offset {lc.offset + 20 * i})",
                      "out_channels, kernel, stride > 0", row)
    else:
        ls = HEADER["laser_scale"]
        ck.expect(h["laser_scale"] == 0 and not any(data[ls.offset:ls.end]), at("laser_scale"),
                  f"0 in a {kind} model", h["laser_scale"])
        ck.expect(not any(data[lc.offset:lc.end]), at("laser_convs"), f"zero in a {kind} model", "non-zero")
    if camera:
        ck.expect(h["camera_conv_count"] == 9, at("camera_conv_count"), 9, h["camera_conv_count"])
        ck.expect(h["camera_channels"] % 3 == 0, at("camera_channels"),
                  "a multiple of 3 (RGB images)", h["camera_channels"])
        ck.expect(all(np.isfinite(h["camera_mean"])), at("camera_mean"), "finite", h["camera_mean"])
        ck.expect(all(np.isfinite(v) and v > 0 for v in h["camera_std"]), at("camera_std"),
                  "finite and > 0", h["camera_std"])
        for i, row in enumerate(h["camera_convs"]):
            ck.expect(min(row[:3]) > 0, f"camera conv table row {CAMERA_NAMES[i]} "
                      f"(offset {cc.offset + 16 * i})", "out_channels, kernel, stride > 0", row)
        ranges = h["camera_activation_ranges"]
        if any(v != 0 for v in ranges):                 # calibrated for int8 (format version 2)
            for i in range(len(ranges) // 2):
                lo, hi = ranges[2 * i], ranges[2 * i + 1]
                ck.expect(np.isfinite(lo) and np.isfinite(hi) and lo <= 0 < hi,
                          f"camera_activation_ranges[{2 * i}..{2 * i + 1}] ({CAMERA_NAMES[i]} output)",
                          "finite lo <= 0 < hi, or all 16 values 0 (not calibrated)", (lo, hi))
    else:
        for name in ("camera_mean", "camera_std", "camera_convs", "camera_activation_ranges"):
            f = HEADER[name]
            ck.expect(not any(data[f.offset:f.end]), at(name), f"zero in a {kind} model", "non-zero")
    ck.expect(h["head_hidden"] > 0, at("head_hidden"), "> 0", h["head_hidden"])
    for name in ("rotation", "translation"):
        ck.expect(h[f"{name}_classes"] >= 2, at(f"{name}_classes"), ">= 2", h[f"{name}_classes"])
        ck.expect(np.isfinite(h[f"{name}_lo"]), at(f"{name}_lo"), "finite", h[f"{name}_lo"])
        w = h[f"{name}_width"]
        ck.expect(np.isfinite(w) and w > 0, at(f"{name}_width"), "finite and > 0", w)
    if ck.errors:
        raise FormatError()
    return h


def expected_shapes(ck: Checker, h: dict) -> dict:
    """name -> shape the model kind needs, derived from the header alone."""
    kind = h["kind"]
    shapes = {}
    if kind in ("fusion", "laser"):
        c, n = h["laser_channels"], h["laser_length"]
        for i, (out, k, s, p, pool) in enumerate(h["laser_convs"]):
            shapes[f"laser.conv{i + 1}.weight"] = (out, c, k)
            shapes[f"laser.conv{i + 1}.bias"] = (out,)
            n = conv_out(n, k, s, p)
            if pool:
                n //= pool
            if n <= 0:
                ck.fatal(f"laser conv table row {i + 1}", "a positive output length", n)
            c = out
        h["laser_out"] = (n, c)
        shapes["laser.fc.weight"] = (h["laser_features"], n * c)
        shapes["laser.fc.bias"] = (h["laser_features"],)
    if kind in ("fusion", "camera"):
        c, hh, ww = h["camera_channels"], h["camera_height"], h["camera_width"]
        for name, (out, k, s, p) in zip(CAMERA_NAMES, h["camera_convs"]):
            shapes[f"camera.{name}.weight"] = (out, c, k, k)
            shapes[f"camera.{name}.bias"] = (out,)
            hh, ww = conv_out(hh, k, s, p), conv_out(ww, k, s, p)
            if hh <= 0 or ww <= 0:
                ck.fatal(f"camera conv table row {name}", "a positive output size", (hh, ww))
            c = out
        h["camera_out"] = (hh, ww, c)
        shapes["camera.fc.weight"] = (h["camera_features"], hh * ww * c)
        shapes["camera.fc.bias"] = (h["camera_features"],)
    n_in = {"fusion": h["laser_features"] + h["camera_features"], "laser": h["laser_features"],
            "camera": h["camera_features"]}[kind]
    for head, k in (("head_rotation", h["rotation_classes"]),
                    ("head_translation", h["translation_classes"])):
        shapes[f"{head}.fc1.weight"] = (h["head_hidden"], n_in)
        shapes[f"{head}.fc1.bias"] = (h["head_hidden"],)
        shapes[f"{head}.fc2.weight"] = (k - 1, h["head_hidden"])
        shapes[f"{head}.fc2.bias"] = (k - 1,)
    if h["translation_prior"] == 1:
        shapes["head_translation.log_prior"] = (h["translation_classes"],)
    return shapes


# ---- tensor table ---------------------------------------------------------------------------------

def parse_table(ck: Checker, data: bytes, h: dict) -> dict:
    shapes = expected_shapes(ck, h)
    entries, tensors = [], {}
    for i in range(h["tensor_count"]):
        off = HEADER_BYTES + ENTRY_BYTES * i
        raw, dtype, ndim = (weight_layout.unpack(data, ENTRY[k], off) for k in ("name", "dtype", "ndim"))
        dims = weight_layout.unpack(data, ENTRY["dims"], off)
        t_off, nbytes = (weight_layout.unpack(data, ENTRY[k], off) for k in ("offset", "nbytes"))
        where = f"tensor table entry {i} (offset {off})"
        nul = raw.find(b"\0")
        if nul < 1 or any(raw[nul:]) or not all(0x20 <= b < 0x7F for b in raw[:nul]):
            ck.error(f"{where} name", "1-55 printable ASCII characters, NUL-padded", raw)
            continue
        name = raw[:nul].decode("ascii")
        where = f"tensor {name} ({where})"
        if name in tensors or any(e[0] == name for e in entries):
            ck.error(f"{where} name", "unique names", "a duplicate")
            continue
        if not ck.expect(dtype in DTYPES, f"{where} dtype", "1 (f32) or 2 (f16)", dtype):
            continue
        if not ck.expect(1 <= ndim <= 4, f"{where} ndim", "1-4", ndim):
            continue
        shape = tuple(dims[:ndim])
        ck.expect(all(d == 0 for d in dims[ndim:]), f"{where} dims", "unused dims zero", dims)
        if name not in shapes:
            ck.error(f"{where}", f"only tensors a {h['kind']} model needs", "an unexpected tensor")
            continue
        ck.expect(shape == shapes[name], f"{where} dims", shapes[name], shape)
        size = DTYPES[dtype][1].itemsize
        ck.expect(nbytes == int(np.prod(shape)) * size, f"{where} nbytes",
                  f"product(dims) * {size} = {int(np.prod(shape)) * size}", nbytes)
        ck.expect(t_off % ALIGNMENT == 0, f"{where} offset", f"a multiple of {ALIGNMENT}", t_off)
        if not ck.expect(h["data_offset"] <= t_off and t_off + nbytes <= len(data), f"{where} offset",
                         f"[offset, offset + nbytes) inside [data_offset {h['data_offset']}, "
                         f"file_size {len(data)})", f"[{t_off}, {t_off + nbytes})"):
            continue
        entries.append((name, DTYPES[dtype][0], shape, t_off, nbytes))
        if shape == shapes[name] and nbytes == int(np.prod(shape)) * size:
            t = np.frombuffer(data, DTYPES[dtype][1], int(np.prod(shape)), t_off).reshape(shape)
            bad = ~np.isfinite(t)
            if ck.expect(not bad.any(), f"{where} values", "all finite",
                         f"{int(bad.sum())} non-finite"):
                tensors[name] = t.astype(np.float64)
    spans = sorted((e[3], e[3] + e[4], e[0]) for e in entries)
    for (a0, a1, an), (b0, b1, bn) in zip(spans, spans[1:]):
        ck.expect(a1 <= b0, f"tensors {an} and {bn}", "no overlap", f"[{a0}, {a1}) and [{b0}, {b1})")
    missing = [n for n in shapes if n not in {e[0] for e in entries}]
    ck.expect(not missing, "tensor table", f"every tensor a {h['kind']} model needs",
              f"missing {missing}")
    lp = tensors.get("head_translation.log_prior")
    if lp is not None:  # the log of a distribution (the engine's tolerance: weight_file.hpp)
        ck.expect(bool((lp <= 0).all()), "tensor 'head_translation.log_prior' values", "log probabilities (<= 0)",
                  f"{int((lp > 0).sum())} positive")
        total = float(np.exp(lp).sum())
        ck.expect(abs(total - 1.0) <= LOG_PRIOR_SUM_TOLERANCE, "tensor 'head_translation.log_prior'",
                  f"exponentials summing to 1 (within {LOG_PRIOR_SUM_TOLERANCE})", f"a sum of {total:.6f}")
    h["entries"] = entries
    if ck.errors:
        raise FormatError()
    return tensors


# ---- an independent forward pass, channel-innermost -------------------------------------------------

def conv1d_nlc(x, w, b, s, p):
    """x [L, C], w [O, C, k] -> [L', O]."""
    k = w.shape[2]
    xp = np.pad(x, ((p, p), (0, 0)))
    win = np.lib.stride_tricks.sliding_window_view(xp, k, axis=0)[::s]        # [L', C, k]
    return np.tensordot(win, w, axes=([1, 2], [1, 2])) + b


def conv2d_nhwc(x, w, b, s, p):
    """x [H, W, C], w [O, C, k, k] -> [H', W', O]."""
    k = w.shape[2]
    xp = np.pad(x, ((p, p), (p, p), (0, 0)))
    win = np.lib.stride_tricks.sliding_window_view(xp, (k, k), axis=(0, 1))[::s, ::s]  # [H', W', C, k, k]
    return np.tensordot(win, w, axes=([2, 3, 4], [1, 2, 3])) + b


def forward(h, t, scans, images):
    """scans [2, L] m or None; images [2, H, W, 3] uint8 or None -> (rotation, translation) logits."""
    feats = []
    if images is not None:
        x = np.concatenate([images[0], images[1]], axis=-1).astype(np.float64)  # [H, W, 6]
        mean = np.array(h["camera_mean"] * 2, dtype=np.float64)
        std = np.array(h["camera_std"] * 2, dtype=np.float64)
        x = (x / 255.0 - mean) / std
        for name, (_, _, s, p) in zip(CAMERA_NAMES, h["camera_convs"]):
            x = conv2d_nhwc(x, t[f"camera.{name}.weight"], t[f"camera.{name}.bias"], s, p)
            x = np.where(x > 0, x, 0.1 * x)
        f = t["camera.fc.weight"] @ x.reshape(-1) + t["camera.fc.bias"]          # (h*W + w)*C + c
        feats.append(np.maximum(f, 0))
    if scans is not None:
        x = scans.T.astype(np.float64) * h["laser_scale"]                         # [L, 2]
        for i, (_, _, s, p, pool) in enumerate(h["laser_convs"]):
            x = np.maximum(conv1d_nlc(x, t[f"laser.conv{i + 1}.weight"],
                                      t[f"laser.conv{i + 1}.bias"], s, p), 0)
            if pool:
                n = x.shape[0] // pool
                x = x[:n * pool].reshape(n, pool, -1).mean(axis=1)
        f = t["laser.fc.weight"] @ x.reshape(-1) + t["laser.fc.bias"]            # l*C + c
        feats.append(np.maximum(f, 0))
    f = np.concatenate(feats)                                                     # camera first
    out = []
    for head in ("head_rotation", "head_translation"):
        hid = np.maximum(t[f"{head}.fc1.weight"] @ f + t[f"{head}.fc1.bias"], 0)
        out.append(t[f"{head}.fc2.weight"] @ hid + t[f"{head}.fc2.bias"])
    return out


def check_golden(path: str, h: dict, t: dict) -> bool:
    data = open(path, "rb").read()
    ck = Checker(path)
    if len(data) < 36 or data[:8] != b"FUSIONGD":
        print(f"{path}: magic: expected b'FUSIONGD' and >= 36 bytes, found {data[:8]!r}, {len(data)} bytes")
        return False
    version, n, L, H, W, r_out, t_out = struct.unpack_from("<7I", data, 8)
    kind = h["kind"]
    want = {"version": 1,
            "laser_length": h["laser_length"] if kind != "camera" else 0,
            "camera_height": h["camera_height"] if kind != "laser" else 0,
            "camera_width": h["camera_width"] if kind != "laser" else 0,
            "rotation_outputs": h["rotation_classes"] - 1,
            "translation_outputs": h["translation_classes"] - 1}
    found = {"version": version, "laser_length": L, "camera_height": H, "camera_width": W,
             "rotation_outputs": r_out, "translation_outputs": t_out}
    for k in want:
        ck.expect(want[k] == found[k], k, f"{want[k]} (from the weight file)", found[k])
    if kind != "camera":
        ck.expect(h["laser_channels"] == 2, "laser_channels of the weight file",
                  "2 (a golden case holds two scans)", h["laser_channels"])
    if kind != "laser":
        ck.expect(h["camera_channels"] == 6, "camera_channels of the weight file",
                  "6 (a golden case holds two RGB images)", h["camera_channels"])
    case = 8 * L + 6 * H * W + 4 * (r_out + t_out)
    ck.expect(len(data) == 36 + n * case, "file size", f"36 + {n} cases * {case} = {36 + n * case}",
              len(data))
    if ck.errors:
        print("\n".join(ck.errors))
        return False
    worst = 0.0
    scale = 1.0
    off = 36
    for i in range(n):
        scans = np.frombuffer(data, "<f4", 2 * L, off).reshape(2, L) if L else None
        off += 8 * L
        images = np.frombuffer(data, np.uint8, 6 * H * W, off).reshape(2, H, W, 3) if H else None
        off += 6 * H * W
        g_rot = np.frombuffer(data, "<f4", r_out, off).astype(np.float64)
        off += 4 * r_out
        g_trans = np.frombuffer(data, "<f4", t_out, off).astype(np.float64)
        off += 4 * t_out
        rot, trans = forward(h, t, scans, images)
        worst = max(worst, np.abs(rot - g_rot).max(), np.abs(trans - g_trans).max())
        scale = max(scale, np.abs(g_rot).max(), np.abs(g_trans).max())
    tol = 1e-5 * scale
    ok = worst <= tol
    print(f"{path}: {n} cases; numpy NLC/NHWC float64 forward vs golden logits: max |diff| "
          f"{worst:.3g} (max |logit| {scale:.3g}, tolerance {tol:.3g}) {'OK' if ok else 'MISMATCH'}")
    return ok


# ---- main ---------------------------------------------------------------------------------------------

def print_report(path: str, h: dict) -> None:
    kind = h["kind"]
    print(f"{path}: fusion-v1 weight file, format_version {h['format_version']}, kind {kind} "
          f"({h['model_kind']}), {h['file_size']} bytes, crc32 {h['checksum']:08x}")
    print(f"  tensor_count {h['tensor_count']}, table_offset {h['table_offset']}, "
          f"data_offset {h['data_offset']}")
    if kind != "camera":
        print(f"  laser: channels {h['laser_channels']}, length {h['laser_length']}, "
              f"features {h['laser_features']}, scale {h['laser_scale']!r}; convs "
              f"(out, k, stride, pad, pool): {[tuple(r) for r in h['laser_convs']]}; "
              f"output L x C = {h['laser_out'][0]} x {h['laser_out'][1]}")
    if kind != "laser":
        print(f"  camera: channels {h['camera_channels']}, H x W {h['camera_height']} x "
              f"{h['camera_width']}, features {h['camera_features']}, mean "
              f"{tuple(round(v, 7) for v in h['camera_mean'])}, std "
              f"{tuple(round(v, 7) for v in h['camera_std'])}; convs (out, k, stride, pad): "
              f"{[tuple(r) for r in h['camera_convs']]}; output H x W x C = "
              f"{' x '.join(map(str, h['camera_out']))}")
    print(f"  head_hidden {h['head_hidden']}; rotation K {h['rotation_classes']}, lo "
          f"{h['rotation_lo']!r} rad ({np.degrees(h['rotation_lo']):.6g} deg), width "
          f"{h['rotation_width']!r} rad ({np.degrees(h['rotation_width']):.6g} deg); translation K "
          f"{h['translation_classes']}, lo {h['translation_lo']!r} m, width {h['translation_width']!r} m")
    print(f"  {'name':<32} {'dtype':<5} {'shape':<18} {'offset':>8} {'nbytes':>8}")
    for name, dtype, shape, off, nbytes in h["entries"]:
        print(f"  {name:<32} {dtype:<5} {'x'.join(map(str, shape)):<18} {off:>8} {nbytes:>8}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--golden", help="also check this golden file's logits against the file's tensors")
    ap.add_argument("--quiet", action="store_true", help="print only the summary line")
    args = ap.parse_args()
    data = open(args.file, "rb").read()
    ck = Checker(args.file)
    try:
        h = parse_header(ck, data)
        t = parse_table(ck, data, h)
    except FormatError:
        print("\n".join(ck.errors), file=sys.stderr)
        print(f"{args.file}: INVALID ({len(ck.errors)} error(s))", file=sys.stderr)
        return 1
    if args.quiet:
        print(f"{args.file}: valid fusion-v1 {h['kind']} weight file, {h['tensor_count']} tensors, "
              f"{h['file_size']} bytes")
    else:
        print_report(args.file, h)
    if args.golden and not check_golden(args.golden, h, t):
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
