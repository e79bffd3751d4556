"""A weight file back into a training checkpoint: the inverse of tools/export_weights.py, to go on
training a shipped model (train.py --warm-start, --init-from) when its checkpoint is not at hand.

    /usr/bin/python3 tools/import_weights.py MODEL.fwt OUT.pt [--config quarter-camera] [--heads paper|wide]

The file holds the folded network (docs/weight-format.md), so the checkpoint is the model without
what export folds away: no laser BatchNorm and no laser difference input (train with
`--laser-batchnorm off --laser-difference-gain 0`), and each camera BatchNorm2d the identity with the
folded bias as its shift (mean 0, variance 1 - eps, scale 1: exact in eval mode, and fixed under
--freeze-branches). The fully connected layers get back PyTorch's channel-major flatten. In eval
mode the checkpoint gives the file's logits (f16 values, float32 arithmetic): the test
tests/python/test_import_weights.py checks this.

--heads wide widens the ordinal heads (docs/spec.md §6) to train.py --heads wide's bins at the same
class widths: each threshold the file has keeps its row of fc2 and its bias; each new one beyond an
edge copies the edge threshold's row with its bias moved on by the mean bias step of the 16
thresholds nearest that edge (at least 0.1 a threshold), so that the widened head reads every pair
as the file did and learns the new classes from there.

--config names train.py's configuration the checkpoint must match (the sizes of the sensor the file
lacks come from it); the file's own sizes must equal it, or the import fails naming the field.
"""
import argparse
import dataclasses
import math
import sys

import numpy as np
import torch

import check_weight_file as cwf
import train   # its configurations and head bins (importing it parses nothing)
from fusionpy import errors
from fusionpy.model import BATCHNORM_EPS, FusionV1, ModelConfig

MIN_BIAS_STEP = 0.1
EDGE_THRESHOLDS = 16


def fail(msg: str) -> None:
    errors.fail("import_weights", msg)


def read_file(path: str):
    try:
        data = open(path, "rb").read()
    except OSError as e:
        fail(f"{path}: cannot read: {e.strerror}")
    ck = cwf.Checker(path)
    try:
        h = cwf.parse_header(ck, data)
        t = cwf.parse_table(ck, data, h)
    except cwf.FormatError:
        fail("; ".join(ck.errors))
    return h, t


def file_config(h: dict, base: ModelConfig, path: str) -> ModelConfig:
    """The file's sizes on top of `base`, which they must equal for the sensors the file has."""
    laser, camera = h["kind"] in ("fusion", "laser"), h["kind"] in ("fusion", "camera")
    fields = {}   # checked in this order: the layer tables first, the error names the first mismatch
    if laser:
        fields.update(laser_convs=tuple(tuple(int(v) for v in row) for row in h["laser_convs"]),
                      laser_channels=h["laser_channels"], laser_length=h["laser_length"],
                      laser_features=h["laser_features"], laser_scale=float(h["laser_scale"]))
    if camera:
        fields.update(camera_convs=tuple(tuple(int(v) for v in row) for row in h["camera_convs"]),
                      camera_channels=h["camera_channels"], camera_height=h["camera_height"],
                      camera_width=h["camera_width"], camera_features=h["camera_features"],
                      camera_mean=tuple(float(v) for v in h["camera_mean"]),
                      camera_std=tuple(float(v) for v in h["camera_std"]))
    fields["head_hidden"] = h["head_hidden"]
    want = dataclasses.asdict(base)
    for k, v in fields.items():
        ref = want[k]
        same = math.isclose(v, ref, rel_tol=1e-6) if isinstance(v, float) else \
            (np.allclose(v, ref, rtol=1e-6) if k in ("camera_mean", "camera_std") else v == ref)
        if not same:
            fail(f"{path}: {k}: expected {ref} (--config), found {v}")
    heads = {}
    for head in ("rotation", "translation"):
        heads[f"{head}_classes"] = int(h[f"{head}_classes"])
        heads[f"{head}_lo"] = float(h[f"{head}_lo"])
        heads[f"{head}_width"] = float(h[f"{head}_width"])
    return dataclasses.replace(base, laser_batchnorm=False, laser_difference_gain=0.0, **heads)


def threshold_offset(lo: float, width: float, k: int, new_lo: float, new_width: float, new_k: int,
                     where: str) -> int:
    """Where a head of k classes from lo sits among the thresholds of a wider one at the same bin
    width: new threshold j is old threshold j - offset. Stops naming `where` unless the old bins are
    the new ones' (same width, aligned, inside)."""
    shift = (lo - new_lo) / new_width
    offset = int(round(shift))
    if not math.isclose(width, new_width, rel_tol=1e-6) or abs(shift - offset) > 1e-6 or offset < 0 \
            or offset + k > new_k:
        fail(f"{where}: expected bins inside the wide head's ({new_k} classes of {new_width:.6g} from "
             f"{new_lo:.6g}), found {k} classes of {width:.6g} from {lo:.6g}")
    return offset


def widen(w: np.ndarray, b: np.ndarray, lo: float, width: float, new_lo: float, new_k: int, where: str):
    """fc2 of one head ([K-1, hidden], [K-1]) -> [new_k - 1, hidden], [new_k - 1] at the same width."""
    old = b.shape[0]
    offset = threshold_offset(lo, width, old + 1, new_lo, width, new_k, where)
    n = min(EDGE_THRESHOLDS, old - 1)
    step_lo = max(float(np.mean(b[:n] - b[1:n + 1])), MIN_BIAS_STEP)     # biases fall along the thresholds
    step_hi = max(float(np.mean(b[old - n - 1:old - 1] - b[old - n:old])), MIN_BIAS_STEP)
    nw = np.empty((new_k - 1, w.shape[1]), dtype=np.float64)
    nb = np.empty(new_k - 1, dtype=np.float64)
    for j in range(new_k - 1):
        i = j - offset
        if i < 0:
            nw[j], nb[j] = w[0], b[0] + (-i) * step_lo
        elif i >= old:
            nw[j], nb[j] = w[old - 1], b[old - 1] - (i - old + 1) * step_hi
        else:
            nw[j], nb[j] = w[i], b[i]
    return nw, nb


def state_dict(model: FusionV1, t: dict) -> dict:
    """The model's state_dict filled from the file's (folded, channel-innermost) tensors."""
    cfg, kind = model.cfg, model.kind
    sd = {k: v.clone() for k, v in model.state_dict().items()}

    def put(name, value):
        value = np.asarray(value, dtype=np.float64)
        if tuple(sd[name].shape) != value.shape:
            fail(f"{name}: expected shape {tuple(sd[name].shape)}, found {value.shape}")
        sd[name] = torch.from_numpy(value).to(sd[name].dtype)

    if kind in ("fusion", "laser"):
        for i in range(1, 7):
            put(f"laser.conv{i}.weight", t[f"laser.conv{i}.weight"])
            put(f"laser.conv{i}.bias", t[f"laser.conv{i}.bias"])
        c, l = cfg.laser_convs[-1][0], cfg.laser_lengths()[-1]
        w = t["laser.fc.weight"]                                     # [F, L*C] (l*C + c)
        put("laser.fc.weight", w.reshape(w.shape[0], l, c).transpose(0, 2, 1).reshape(w.shape[0], c * l))
        put("laser.fc.bias", t["laser.fc.bias"])
    if kind in ("fusion", "camera"):
        for name in cwf.CAMERA_NAMES:
            w = t[f"camera.{name}.weight"]
            put(f"camera.{name}.conv.weight", w)
            out = w.shape[0]
            put(f"camera.{name}.bn.weight", np.ones(out))
            put(f"camera.{name}.bn.bias", t[f"camera.{name}.bias"])
            put(f"camera.{name}.bn.running_mean", np.zeros(out))
            put(f"camera.{name}.bn.running_var", np.full(out, 1.0 - BATCHNORM_EPS))
        c = cfg.camera_convs[-1][0]
        h, wd = cfg.camera_sizes()[-1]
        w = t["camera.fc.weight"]                                    # [F, H*W*C] ((h*W + w)*C + c)
        put("camera.fc.weight", w.reshape(w.shape[0], h, wd, c).transpose(0, 3, 1, 2).reshape(w.shape[0], c * h * wd))
        put("camera.fc.bias", t["camera.fc.bias"])
    for head in ("head_rotation", "head_translation"):
        for fc in ("fc1", "fc2"):
            put(f"{head}.{fc}.weight", t[f"{head}.{fc}.weight"])
            put(f"{head}.{fc}.bias", t[f"{head}.{fc}.bias"])
    return sd


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", help="a fusion-v1 weight file (.fwt)")
    ap.add_argument("out", help="the checkpoint to write ({config, kind, state_dict}, train.py's format)")
    ap.add_argument("--config", default="quarter-camera",
                    help="train.py's --config the checkpoint is for (default quarter-camera, the shipped files')")
    ap.add_argument("--heads", choices=train.HEADS, default="paper",
                    help="paper (default): the file's own heads; wide: widened to train.py --heads wide's bins")
    args = ap.parse_args(argv)
    if args.config not in train.CONFIGS:
        fail(f"--config: expected one of {sorted(train.CONFIGS)}, found {args.config!r}")
    h, t = read_file(args.file)
    cfg = file_config(h, train.CONFIGS[args.config](), args.file)
    if args.heads == "wide":
        WIDE = train.head_bins("wide")
        for head, name in (("rotation", "head_rotation"), ("translation", "head_translation")):
            w, b = widen(t[f"{name}.fc2.weight"], t[f"{name}.fc2.bias"], getattr(cfg, f"{head}_lo"),
                         getattr(cfg, f"{head}_width"), WIDE[f"{head}_lo"], WIDE[f"{head}_classes"],
                         f"{args.file}: {name}")
            t[f"{name}.fc2.weight"], t[f"{name}.fc2.bias"] = w, b
        cfg = dataclasses.replace(cfg, **WIDE)
    model = FusionV1(cfg, h["kind"])
    model.load_state_dict(state_dict(model, t), strict=True)
    blob = {"config": dataclasses.asdict(cfg), "kind": h["kind"], "state_dict": model.state_dict()}
    torch.save(blob, args.out)
    print(f"{args.out}: {h['kind']} checkpoint from {args.file} ({args.heads} heads: Δd {cfg.translation_classes} "
          f"classes from {cfg.translation_lo} m, Δθ {cfg.rotation_classes} from {math.degrees(cfg.rotation_lo):.1f}°)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
