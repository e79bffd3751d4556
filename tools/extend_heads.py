"""Extend a shipped model's paper heads to the wide heads without changing what it reads in range.

    /usr/bin/python3 tools/extend_heads.py MODEL.fwt OUT_DIR --train CACHE ... --val CACHE ...
        [--hidden 64] [--epochs 30] [--lr 1e-3] [--batch-size 256] [--max-pairs 240000]
        [--strides 1 2] [--tail-margin 0.1] [--beta 10] [--dropout 0.1] [--seed 0] [--threads 2]
        [--config quarter-camera]

The wide heads (train.py --heads wide: Δd over [0, 4.0) m, Δθ over ±10°, at the paper's 1 cm and 0.1°
bins) hold every threshold of the paper heads plus new ones beyond each edge (docs/spec.md §6: head
output j is the logit of P(class > j)). Here the file's network is frozen whole, branches and heads,
and only the new thresholds are learnt:

    hidden  = [relu(fc1 f) ; relu(fc1_ext f)]                     [hidden + H]
    logit_j = fc2_j · hidden[:hidden]        for the file's thresholds (unchanged)
    logit_j = fc2_ext_j · hidden             for the new ones (they read both parts)

so that the extended model is one fusion-v1 network with head_hidden = hidden + H, whose in-range
thresholds give the file's logits exactly (the script checks it), and a pair beyond the file's edge
can be expressed where the file clipped it. Fine-tuning the whole network to wide heads
(tools/train_wide.sh's default recipe) moved the city readings; this cannot.

Steps, each resumable (run the same command again):
  features  the head input f of the frozen network for every pair (pairs (i, i + s) at --strides of
            the caches' poses, no mirroring; at most --max-pairs training pairs drawn with --seed),
            OUT_DIR/features/{train,val}-NNNNN.npz in chunks of 4096 pairs;
  tail      pairs far beyond the wide heads (Δd above 4.0 m, or |Δθ| above 10°, by more than
            --tail-margin of the edge) are left out of training and validation. The wide top class
            holds every motion beyond 4.0 m; the stride-2 pairs of the fast trajectories (6-8 m)
            outnumbered the 3-4 m pairs there, and a first run without the margin read 3.3-3.9 m
            validation frames into the top class (flagged out of range, 39 of 224 frames). Pairs
            just beyond the edge still teach the top class;
  train     the new thresholds' BCE (Δd + beta Δθ, train.py's loss restricted to them) by AdamW at
            --lr with a cosine decay over --epochs, dropout --dropout on f and on the new hidden
            units; OUT_DIR/last.pt after every epoch (resume exact: the shuffle depends on seed and
            epoch), OUT_DIR/best.pt at the lowest validation loss, OUT_DIR/train_log.jsonl;
  merge     OUT_DIR/extended.pt: the extended network in tools/fusionpy/model.py's checkpoint format
            from best.pt, with "translation_log_prior" for tools/export_weights.py
            --translation-prior: the file's prior in range and, beyond its edge, the file's top class's
            value (the file's prior censors its top class to its neighbour's count: the same rule
            carried on, so that flat-prior decoding divides nothing new out beyond the edge).

The file must have the paper heads (or any heads inside the wide ones at the same bin widths); the
wide bins come from train.py.
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import os
import sys
import time

import numpy as np

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")   # as train.py: idle threads sleep on a shared machine
import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402

import import_weights  # noqa: E402  (the file back into a checkpoint)
import train  # noqa: E402  (its configurations and head bins)
from fusionpy import errors, safe_checkpoint, training_data as td  # noqa: E402
from fusionpy.model import FusionV1  # noqa: E402
from fusionpy.ordinal import classes_from_values  # noqa: E402

CHUNK = 4096
STATE_VERSION = 1


def fail(msg: str) -> None:
    errors.fail("extend_heads", msg)


@dataclasses.dataclass
class Extension:
    """Where the file's thresholds sit among the wide head's: wide output j is file output j - offset
    for offset <= j < offset + old; the others are new."""
    head: str          # "rotation" | "translation"
    old: int           # the file's thresholds (K - 1)
    wide: int          # the wide head's thresholds
    offset: int

    @property
    def new_index(self) -> np.ndarray:
        j = np.arange(self.wide)
        return j[(j < self.offset) | (j >= self.offset + self.old)]


def extension_of(cfg, wide: dict, head: str, where: str) -> Extension:
    lo, width, k = getattr(cfg, f"{head}_lo"), getattr(cfg, f"{head}_width"), getattr(cfg, f"{head}_classes")
    wlo, wwidth, wk = wide[f"{head}_lo"], wide[f"{head}_width"], wide[f"{head}_classes"]
    offset = import_weights.threshold_offset(lo, width, k, wlo, wwidth, wk, f"{where}: {head} head")
    if k == wk:
        fail(f"{where}: {head} head: expected fewer classes than the wide head's {wk}, found {k}: "
             f"nothing to extend")
    return Extension(head, k - 1, wk - 1, offset)


def load_file(path: str, config: str):
    """The file as a frozen FusionV1 (eval mode) and its raw tensors."""
    h, t = import_weights.read_file(path)
    cfg = import_weights.file_config(h, train.CONFIGS[config](), path)
    model = FusionV1(cfg, h["kind"])
    model.load_state_dict(import_weights.state_dict(model, t), strict=True)
    model.eval()
    for p in model.parameters():
        p.requires_grad_(False)
    return model, t


# ---- features ---------------------------------------------------------------------------------------

def pair_set(model: FusionV1, paths, strides, max_pairs: int, seed: int) -> td.PairSet:
    kind = model.kind
    need_scans, need_images = kind in ("fusion", "laser"), kind in ("fusion", "camera")
    try:
        caches = td.open_caches(paths, need_scans, need_images, model.cfg)
        pairs = td.PairSet(caches, need_scans, need_images)
        pairs.augment(strides, False, model.cfg)
    except td.CacheError as e:
        fail(str(e))
    pairs.subsample_random(max_pairs, seed)
    return pairs


def features(model: FusionV1, pairs: td.PairSet, folder: str, name: str, log) -> dict:
    """{"f": [N, in] f32, "delta_d": [N], "delta_theta": [N]}, computed chunk by chunk into
    folder/name-NNNNN.npz (a chunk on disk is not computed again)."""
    os.makedirs(folder, exist_ok=True)
    n = len(pairs)
    chunks = []
    start = time.time()
    for c, s in enumerate(range(0, n, CHUNK)):
        path = os.path.join(folder, f"{name}-{c:05d}.npz")
        pos = np.arange(s, min(s + CHUNK, n))
        if not os.path.exists(path):
            out = []
            for b in range(0, len(pos), 64):
                batch = pairs.batch(pos[b:b + 64])
                scans = torch.from_numpy(batch["scans"]) if batch["scans"] is not None else None
                images = td.images_to_chw(batch["images"], "cpu") if batch["images"] is not None else None
                with torch.no_grad():
                    out.append(model.features(scans, images).numpy().astype(np.float32))
            rows = pairs.rows[pos]
            tmp = path + ".tmp.npz"
            np.savez(tmp, f=np.concatenate(out), delta_d=pairs.delta_d[rows], delta_theta=pairs.delta_theta[rows])
            os.replace(tmp, path)
            log(f"features {name}: {min(s + CHUNK, n)}/{n} pairs, {time.time() - start:.0f} s")
        chunks.append(np.load(path))
    return {k: np.concatenate([ch[k] for ch in chunks]) for k in ("f", "delta_d", "delta_theta")}


# ---- the new thresholds -----------------------------------------------------------------------------

class HeadExtension(torch.nn.Module):
    """The new hidden units and the new thresholds of one head, on the frozen head's fc1."""

    def __init__(self, fc1: torch.nn.Linear, ext: Extension, hidden: int, dropout: float):
        super().__init__()
        self.fc1 = fc1                                     # frozen, the file's
        self.ext = ext
        self.fc1_ext = torch.nn.Linear(fc1.in_features, hidden)
        self.fc2_ext = torch.nn.Linear(fc1.out_features + hidden, len(ext.new_index))
        torch.nn.init.kaiming_normal_(self.fc1_ext.weight, nonlinearity="relu")
        torch.nn.init.zeros_(self.fc1_ext.bias)
        torch.nn.init.normal_(self.fc2_ext.weight, std=0.01)
        # Start every new threshold where the pairs in range put it: below the file's lowest
        # threshold P(class > j) = 1, above its highest 0 (logit ±8).
        with torch.no_grad():
            self.fc2_ext.bias.copy_(torch.from_numpy(np.where(ext.new_index < ext.offset, 8.0, -8.0)))
        self.drop = torch.nn.Dropout(dropout)

    def forward(self, f: torch.Tensor) -> torch.Tensor:     # f [B, in] -> [B, new thresholds]
        f = self.drop(f)
        h = torch.cat([F.relu(self.fc1(f)), self.drop(F.relu(self.fc1_ext(f)))], dim=1)
        return self.fc2_ext(h)


def new_targets(values: np.ndarray, ext: Extension, lo: float, width: float, classes: int) -> torch.Tensor:
    """[N, new thresholds] 0/1 targets of the wide head's classes at its new thresholds."""
    cls = torch.from_numpy(classes_from_values(values, lo, width, classes).astype(np.int64))
    return (cls.unsqueeze(-1) > torch.from_numpy(ext.new_index)).to(torch.float32)   # docs/spec.md §6


def loss_of(exts, data, rows, targets, beta: float) -> torch.Tensor:
    f = torch.from_numpy(data["f"][rows])
    rot = F.binary_cross_entropy_with_logits(exts["rotation"](f), targets["rotation"][rows], reduction="sum")
    tra = F.binary_cross_entropy_with_logits(exts["translation"](f), targets["translation"][rows], reduction="sum")
    return (tra + beta * rot) / len(rows)


def validation_loss(exts, data, targets, beta: float) -> float:
    for e in exts.values():
        e.eval()
    total, n = 0.0, len(data["f"])
    with torch.no_grad():
        for s in range(0, n, 4096):
            rows = np.arange(s, min(s + 4096, n))
            total += float(loss_of(exts, data, rows, targets, beta)) * len(rows)
    return total / max(n, 1)


def lr_at(epoch_fraction: float, epochs: int, lr: float) -> float:
    return 0.5 * lr * (1.0 + math.cos(math.pi * min(epoch_fraction / epochs, 1.0)))


# ---- merge ------------------------------------------------------------------------------------------

def merged_head(head: torch.nn.Module, e: HeadExtension) -> dict:
    """fc1 [hidden + H, in] and fc2 [wide thresholds, hidden + H] of one extended head."""
    ext, old_h = e.ext, head.fc1.out_features
    fc1_w = torch.cat([head.fc1.weight, e.fc1_ext.weight]).double()
    fc1_b = torch.cat([head.fc1.bias, e.fc1_ext.bias]).double()
    fc2_w = torch.zeros(ext.wide, old_h + e.fc1_ext.out_features, dtype=torch.float64)
    fc2_b = torch.zeros(ext.wide, dtype=torch.float64)
    fc2_w[ext.offset:ext.offset + ext.old, :old_h] = head.fc2.weight.double()
    fc2_b[ext.offset:ext.offset + ext.old] = head.fc2.bias.double()
    new = torch.from_numpy(ext.new_index)
    fc2_w[new] = e.fc2_ext.weight.double()
    fc2_b[new] = e.fc2_ext.bias.double()
    return {"fc1.weight": fc1_w, "fc1.bias": fc1_b, "fc2.weight": fc2_w, "fc2.bias": fc2_b}


def wide_log_prior(t: dict, ext: Extension, path: str):
    """The file's translation log prior carried to the wide classes (module docstring), or None."""
    lp = t.get("head_translation.log_prior")
    if lp is None:
        return None
    lp = np.asarray(lp, np.float64)
    if len(lp) != ext.old + 1:
        fail(f"{path}: head_translation.log_prior: expected {ext.old + 1} values, found {len(lp)}")
    wide = np.empty(ext.wide + 1)
    wide[:ext.offset] = lp[0]
    wide[ext.offset:ext.offset + len(lp)] = lp
    wide[ext.offset + len(lp):] = lp[-1]
    return wide - np.log(np.exp(wide).sum())


def merge(model: FusionV1, exts: dict, t: dict, hidden: int, path: str, record: dict) -> dict:
    wide_cfg = dataclasses.replace(model.cfg, head_hidden=model.cfg.head_hidden + hidden, **train.head_bins("wide"))
    wide = FusionV1(wide_cfg, model.kind)
    sd = {k: v.clone() for k, v in model.state_dict().items()}
    for head in ("rotation", "translation"):
        for k, v in merged_head(getattr(model, f"head_{head}"), exts[head]).items():
            sd[f"head_{head}.{k}"] = v.to(torch.float32)
    wide.load_state_dict(sd, strict=True)
    blob = {"config": dataclasses.asdict(wide_cfg), "kind": model.kind, "state_dict": wide.state_dict(),
            "extension": record}
    lp = wide_log_prior(t, exts["translation"].ext, path)
    if lp is not None:
        blob["translation_log_prior"] = lp.tolist()
    return blob


def check_merged(model: FusionV1, blob: dict, exts: dict, f: np.ndarray) -> float:
    """Largest |logit difference| of the merged network's heads against the file's thresholds and the
    extension's, on head inputs f (must be float rounding only)."""
    wide = FusionV1(train.ModelConfig.from_dict(blob["config"]), blob["kind"]).eval()
    wide.load_state_dict(blob["state_dict"])
    x = torch.from_numpy(f)
    worst = 0.0
    with torch.no_grad():
        for head in ("rotation", "translation"):
            ext = exts[head].ext
            exts[head].eval()
            got = getattr(wide, f"head_{head}")(x)
            old = getattr(model, f"head_{head}")(x)
            worst = max(worst, float((got[:, ext.offset:ext.offset + ext.old] - old).abs().max()),
                        float((got[:, torch.from_numpy(ext.new_index)] - exts[head](x)).abs().max()))
    return worst


# ---- main -------------------------------------------------------------------------------------------

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", help="the fusion-v1 weight file (.fwt) whose heads to extend")
    ap.add_argument("out", help="the run folder (features, checkpoints, extended.pt)")
    ap.add_argument("--train", nargs="+", required=True, metavar="CACHE")
    ap.add_argument("--val", nargs="+", required=True, metavar="CACHE")
    ap.add_argument("--hidden", type=int, default=64, help="new hidden units per head (default 64)")
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--weight-decay", type=float, default=1e-4)
    ap.add_argument("--batch-size", type=int, default=256)
    ap.add_argument("--max-pairs", type=int, default=240000, help="training pairs drawn (0: all)")
    ap.add_argument("--max-val-pairs", type=int, default=20000)
    ap.add_argument("--strides", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--tail-margin", type=float, default=0.1,
                    help="leave out pairs beyond the wide heads' edges by more than this fraction of the edge "
                         "(default 0.1: Δd above 4.4 m, |Δθ| above 11°); -1 keeps every pair")
    ap.add_argument("--beta", type=float, default=10.0, help="loss = BCE_t + beta BCE_r (train.py's 10)")
    ap.add_argument("--dropout", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--config", default="quarter-camera", help="train.py's configuration of the file")
    args = ap.parse_args(argv)
    for name in ("hidden", "epochs", "batch_size"):
        if getattr(args, name) <= 0:
            fail(f"--{name.replace('_', '-')}: expected > 0, found {getattr(args, name)}")
    if args.config not in train.CONFIGS:
        fail(f"--config: expected one of {sorted(train.CONFIGS)}, found {args.config!r}")
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    os.makedirs(args.out, exist_ok=True)
    log_path = os.path.join(args.out, "extend.log")

    def log(msg: str) -> None:
        line = f"{time.strftime('%H:%M:%S')} {msg}"
        print(line, flush=True)
        with open(log_path, "a") as fh:
            fh.write(line + "\n")

    model, t = load_file(args.file, args.config)
    wide = train.head_bins("wide")
    exts_of = {h: extension_of(model.cfg, wide, h, args.file) for h in ("rotation", "translation")}
    options = {k: v for k, v in vars(args).items() if k not in ("out", "threads")}
    # The file by its content: the cached features are the frozen network's, wherever the file lies.
    with open(args.file, "rb") as fh:
        options["file"] = hashlib.sha256(fh.read()).hexdigest()
    opt_path = os.path.join(args.out, "options.json")
    if os.path.exists(opt_path):
        before = json.load(open(opt_path))
        if before != options:
            diff = sorted(k for k in set(before) | set(options) if before.get(k) != options.get(k))
            fail(f"{opt_path}: expected the options this run folder was started with, found other "
                 f"values of {', '.join(diff)} (use a new OUT_DIR)")
    else:
        json.dump(options, open(opt_path, "w"), indent=1)

    folder = os.path.join(args.out, "features")
    data = {"train": features(model, pair_set(model, args.train, args.strides, args.max_pairs, args.seed), folder, "train", log),
            "val": features(model, pair_set(model, args.val, args.strides, args.max_val_pairs, args.seed), folder, "val", log)}
    if args.tail_margin >= 0:
        top_d = wide["translation_lo"] + wide["translation_classes"] * wide["translation_width"]
        edge_r = max(abs(wide["rotation_lo"]), abs(wide["rotation_lo"] + wide["rotation_classes"] * wide["rotation_width"]))
        for split, d in data.items():
            keep = (d["delta_d"] <= top_d * (1 + args.tail_margin)) & \
                (np.abs(d["delta_theta"]) <= edge_r * (1 + args.tail_margin))
            log(f"{split}: {int((~keep).sum())} of {len(keep)} pairs beyond the tail margin left out")
            data[split] = {k: v[keep] for k, v in d.items()}
    targets = {}
    for split, d in data.items():
        targets[split] = {
            "rotation": new_targets(d["delta_theta"], exts_of["rotation"], wide["rotation_lo"], wide["rotation_width"],
                                    wide["rotation_classes"]),
            "translation": new_targets(d["delta_d"], exts_of["translation"], wide["translation_lo"],
                                       wide["translation_width"], wide["translation_classes"])}
        beyond_d = float(np.mean(d["delta_d"] >= model.cfg.translation_lo + (exts_of["translation"].old + 1) *
                                 model.cfg.translation_width))
        log(f"{split}: {len(d['f'])} pairs, {100 * beyond_d:.1f} % beyond the file's Δd edge")

    exts = {h: HeadExtension(getattr(model, f"head_{h}").fc1, exts_of[h], args.hidden, args.dropout)
            for h in ("rotation", "translation")}
    params = [p for e in exts.values() for p in e.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=args.lr, weight_decay=args.weight_decay)
    last, best = os.path.join(args.out, "last.pt"), os.path.join(args.out, "best.pt")
    epoch, history = 0, []
    if os.path.exists(last):
        state = safe_checkpoint.load(last)
        for h in exts:
            exts[h].load_state_dict(state["extensions"][h])
        opt.load_state_dict(state["optimizer"])
        epoch, history = state["epoch"], state["history"]
        torch.set_rng_state(state["torch_rng"])
        log(f"resumed after epoch {epoch}")
    n = len(data["train"]["f"])
    steps = math.ceil(n / args.batch_size)
    while epoch < args.epochs:
        epoch += 1
        start = time.time()
        for e in exts.values():
            e.train()
        order = np.random.default_rng([args.seed, epoch]).permutation(n)
        total = 0.0
        for s in range(steps):
            rows = order[s * args.batch_size:(s + 1) * args.batch_size]
            for g in opt.param_groups:
                g["lr"] = lr_at(epoch - 1 + s / steps, args.epochs, args.lr)
            loss = loss_of(exts, data["train"], rows, targets["train"], args.beta)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss) * len(rows)
        val = validation_loss(exts, data["val"], targets["val"], args.beta)
        history.append({"epoch": epoch, "train_loss": total / n, "val_loss": val, "seconds": time.time() - start})
        improved = val <= min(h["val_loss"] for h in history)
        state = {"version": STATE_VERSION, "extensions": {h: e.state_dict() for h, e in exts.items()},
                 "optimizer": opt.state_dict(), "epoch": epoch, "history": history,
                 "torch_rng": torch.get_rng_state()}
        torch.save(state, last + ".tmp")
        os.replace(last + ".tmp", last)
        if improved:
            torch.save(state, best + ".tmp")
            os.replace(best + ".tmp", best)
        with open(os.path.join(args.out, "train_log.jsonl"), "a") as fh:
            fh.write(json.dumps(history[-1]) + "\n")
        log(f"epoch {epoch}/{args.epochs}: train {total / n:.4f}, val {val:.4f}{' (best)' if improved else ''}, "
            f"{time.time() - start:.1f} s")

    state = safe_checkpoint.load(best)
    for h in exts:
        exts[h].load_state_dict(state["extensions"][h])
        exts[h].eval()
    record = {"file": os.path.basename(args.file), "hidden": args.hidden, "best_epoch": state["epoch"],
              "history": state["history"], "options": options}
    blob = merge(model, exts, t, args.hidden, args.file, record)
    worst = check_merged(model, blob, exts, data["val"]["f"][:2048])
    if worst > 1e-3:
        fail(f"merge: expected the extended heads to give the file's and the extension's logits, found "
             f"a difference of {worst:.3g}")
    out = os.path.join(args.out, "extended.pt")
    torch.save(blob, out)
    log(f"{out}: {model.kind}, heads Δd {blob['config']['translation_classes']} / Δθ "
        f"{blob['config']['rotation_classes']} classes, head_hidden {blob['config']['head_hidden']}, "
        f"best epoch {state['epoch']} (val {state['history'][state['epoch'] - 1]['val_loss']:.4f}), "
        f"merge check {worst:.2g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
