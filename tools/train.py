"""Train fusion-v1 (tools/model.py) on `fusion prep` caches: CNN-Laser, CNN-Cam, or the fusion model.

    /usr/bin/python3 tools/train.py --kind fusion|laser|camera --config paper|tiny-channels \
        --train DIR [DIR ...] --val DIR [DIR ...] --out OUT [--epochs E] [--batch-size B] [--lr 1e-4]
        [--beta 1] [--max-pairs N] [--max-val-pairs N] [--seed S] [--threads 2] [--device auto]
        [--init-from LASER.pt CAMERA.pt [--freeze-branches]] [--resume [CKPT]]
    /usr/bin/python3 tools/train.py --benchmark STEPS --kind K --config C [--batch-size B]

Loss L = BCE_t + beta * BCE_r over the ordinal targets of spec §6 (model.fusion_loss), Adam. The
split is by sequence: each --train / --val DIR is one cache folder (tools/training_data.py). The
paper's two stages: train a laser and a camera model, then `--kind fusion --init-from LASER.pt
CAMERA.pt` copies their branches into the fusion model (the heads stay random: their input differs).

Every epoch writes OUT/last.pt and, when the validation loss improves, OUT/best.pt: the checkpoint
format of tools/model.py ({config, kind, state_dict}, so tools/export_weights.py reads them) plus
optimizer, epoch, RNG state, history and the run's options, so `--resume` continues exactly (the
shuffle depends only on seed and epoch; dropout's RNG state is restored). One JSON line per epoch
goes to OUT/train_log.jsonl: train/val loss, sigma_r (deg) and sigma_t (m) on validation with soft and
hard decoding, seconds. --epochs is the total to reach, also when resuming. `--benchmark` times a few
training steps on synthetic inputs (no caches) and prints pairs/s. OMP_WAIT_POLICY defaults to
PASSIVE (see below); CUDA is used when available (--device auto).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time

import numpy as np

# Idle OpenMP threads sleep instead of spinning (unless the caller set a policy): on a machine whose
# cores are shared with other jobs, spinning threads waiting on a descheduled peer made 2-thread steps
# of the small config up to 10x slower (measured: 3.4 vs 35.8 pairs/s). Must precede `import torch`.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import torch  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from model import (FusionV1, ModelConfig, decode, fusion_loss, load_checkpoint,  # noqa: E402
                   ordinal_bce)
import training_data as td  # noqa: E402

CHECKPOINT_TRAIN_VERSION = 1


def tiny_channels_config() -> ModelConfig:
    """The paper's topology and full input sizes (3601 bins, 416x128) with 1/8 of the camera channels
    and 1/4 of the laser channels, 64 features per sensor and 32 hidden units per head: ~50 MMAC per
    pair instead of ~3.2 GMAC, for smoke tests and CPU budgets. Camera flatten 128 x 2 x 7, laser
    flatten 32 x 56."""
    p = ModelConfig.paper()
    return dataclasses.replace(
        p,
        laser_convs=tuple((c // 4, k, s, pd, pool) for c, k, s, pd, pool in p.laser_convs),
        camera_convs=tuple((c // 8, k, s, pd) for c, k, s, pd in p.camera_convs),
        laser_features=64, camera_features=64, head_hidden=32)


def quarter_camera_config() -> ModelConfig:
    """The paper's network with a quarter of the camera channels (16 -> 32 -> 64 -> 64 -> 128 -> 128
    -> 128 -> 128 -> 256; flatten 256 x 2 x 7 = 3,584): ~1/16 of CNN-Cam's ~3.15 GMAC, so that the
    camera and fusion models train for several epochs within a 2-core CPU session. CNN-Laser, the
    256 features per sensor and the heads are the paper's. The shipped models use it (README)."""
    p = ModelConfig.paper()
    return dataclasses.replace(
        p, camera_convs=tuple((c // 4, k, s, pd) for c, k, s, pd in p.camera_convs))


CONFIGS = {"paper": ModelConfig.paper, "quarter-camera": quarter_camera_config,
           "tiny-channels": tiny_channels_config}

# Options that define a run; on --resume they default to the checkpoint's and must not differ.
RUN_OPTIONS = {"kind": "fusion", "config": "paper", "train": None, "val": None, "beta": 1.0,
               "lr": 1e-4, "batch_size": 8, "max_pairs": 0, "max_val_pairs": 0, "seed": 0,
               "freeze_branches": False, "augment": False, "strides": [0, 1, 2]}


def fail(msg: str) -> None:
    sys.exit(f"train: {msg}")


def uses(kind: str):
    return kind in ("fusion", "laser"), kind in ("fusion", "camera")   # (scans, images)


# ---- progress ----------------------------------------------------------------------------------

class Progress:
    """A plain-text bar on stderr: redrawn in place on a terminal, a line per ~10 % otherwise."""

    def __init__(self, label: str, total: int):
        self.label, self.total = label, max(total, 1)
        self.tty = sys.stderr.isatty()
        self.start = time.monotonic()
        self.next_line = 0.1

    def update(self, done: int, pairs: int, loss: float) -> None:
        frac = done / self.total
        if not self.tty and frac < self.next_line and done < self.total:
            return
        el = time.monotonic() - self.start
        rate = pairs / el if el > 0 else 0.0
        eta = el / frac - el if frac > 0 else 0.0
        bar = "#" * int(frac * 30)
        text = (f"{self.label} [{bar:<30}] {done}/{self.total} loss {loss:.4g} "
                f"{rate:.1f} pairs/s eta {eta:.0f}s")
        if self.tty:
            pad = max(0, getattr(self, "width", 0) - len(text))      # erase a longer previous line
            self.width = len(text)
            sys.stderr.write("\r" + text + " " * pad + ("\n" if done >= self.total else ""))
        else:
            sys.stderr.write(text + "\n")
            while self.next_line <= frac:
                self.next_line += 0.1
        sys.stderr.flush()


# ---- one step / one pass ---------------------------------------------------------------------------

def to_device(batch: dict, device):
    scans = images = None
    if batch["scans"] is not None:
        scans = torch.from_numpy(batch["scans"]).to(device, non_blocking=True)
    if batch["images"] is not None:
        images = td.images_to_chw(batch["images"], device)
    rc = torch.from_numpy(batch["rotation_class"]).to(device)
    tc = torch.from_numpy(batch["translation_class"]).to(device)
    return scans, images, rc, tc


def set_train_mode(model: FusionV1, freeze_branches: bool) -> None:
    model.train()
    if freeze_branches:               # frozen branches: BatchNorm statistics frozen too
        for name in ("laser", "camera"):
            if hasattr(model, name):
                getattr(model, name).eval()


def train_epoch(model, opt, data: td.PairSet, args, epoch: int, device) -> dict:
    set_train_mode(model, args.freeze_branches)
    prog = Progress(f"epoch {epoch} train", data.num_batches(args.batch_size))
    tot = tot_t = tot_r = 0.0
    n = 0
    for b, batch in enumerate(data.batches(args.batch_size, True, args.seed, epoch), 1):
        scans, images, rc, tc = to_device(batch, device)
        rl, tl = model(scans, images)
        bce_t, bce_r = ordinal_bce(tl, tc), ordinal_bce(rl, rc)
        loss = bce_t + args.beta * bce_r
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        k = len(rc)
        tot += loss.item() * k
        tot_t += bce_t.item() * k
        tot_r += bce_r.item() * k
        n += k
        prog.update(b, n, tot / n)
    if not math.isfinite(tot):
        fail(f"epoch {epoch}: the training loss is not finite ({tot}); lower --lr")
    return {"train_loss": tot / n, "train_bce_t": tot_t / n, "train_bce_r": tot_r / n, "train_pairs": n}


@torch.no_grad()
def evaluate(model, data: td.PairSet, args, epoch: int, device) -> dict:
    model.eval()
    cfg = model.cfg
    prog = Progress(f"epoch {epoch} val  ", data.num_batches(args.batch_size))
    tot = tot_t = tot_r = 0.0
    err = {"sigma_r_soft_deg": 0.0, "sigma_r_hard_deg": 0.0, "sigma_t_soft_m": 0.0, "sigma_t_hard_m": 0.0}
    n = 0
    for b, batch in enumerate(data.batches(args.batch_size, False, args.seed, epoch), 1):
        scans, images, rc, tc = to_device(batch, device)
        rl, tl = model(scans, images)
        bce_t, bce_r = ordinal_bce(tl, tc), ordinal_bce(rl, rc)
        k = len(rc)
        tot += (bce_t + args.beta * bce_r).item() * k
        tot_t += bce_t.item() * k
        tot_r += bce_r.item() * k
        dtheta = torch.from_numpy(batch["delta_theta"])
        dd = torch.from_numpy(batch["delta_d"])
        for soft in (True, False):
            th, d = decode(cfg, rl.cpu(), tl.cpu(), soft=soft)
            tag = "soft" if soft else "hard"
            err[f"sigma_r_{tag}_deg"] += math.degrees((th - dtheta).abs().sum().item())
            err[f"sigma_t_{tag}_m"] += (d - dd).abs().sum().item()
        n += k
        prog.update(b, n, tot / n)
    out = {"val_loss": tot / n, "val_bce_t": tot_t / n, "val_bce_r": tot_r / n, "val_pairs": n}
    out.update({k: v / n for k, v in err.items()})
    return out


# ---- checkpoints ------------------------------------------------------------------------------------

def rng_state(device) -> dict:
    st = {"torch": torch.get_rng_state()}
    if device.type == "cuda":
        st["cuda"] = torch.cuda.get_rng_state(device)
    return st


def set_rng_state(st: dict, device) -> None:
    torch.set_rng_state(st["torch"])
    if device.type == "cuda" and "cuda" in st:
        torch.cuda.set_rng_state(st["cuda"], device)


def save_training_checkpoint(path: str, model, opt, epoch: int, best: float, history: list,
                             run: dict, device) -> None:
    state = {k: v.detach().cpu() for k, v in model.state_dict().items()}
    blob = {"config": dataclasses.asdict(model.cfg), "kind": model.kind, "state_dict": state,
            "train_version": CHECKPOINT_TRAIN_VERSION, "optimizer": opt.state_dict(), "epoch": epoch,
            "best_val_loss": best, "history": history, "run": run, "rng": rng_state(device)}
    tmp = path + ".tmp"
    torch.save(blob, tmp)
    os.replace(tmp, path)


def branch_fields(cfg: ModelConfig, branch: str) -> dict:
    d = dataclasses.asdict(cfg)
    return {k: v for k, v in d.items() if k.startswith(branch + "_")}


def init_from(model: FusionV1, paths) -> None:
    """Copy the laser and camera branches of two single-sensor checkpoints into a fusion model."""
    got = {}
    for p in paths:
        try:
            m = load_checkpoint(p)
        except (OSError, RuntimeError, ValueError, KeyError) as e:
            fail(f"--init-from {p}: cannot load the checkpoint: {e}")
        if m.kind not in ("laser", "camera"):
            fail(f"--init-from {p}: field kind: expected 'laser' or 'camera', found {m.kind!r}")
        if m.kind in got:
            fail(f"--init-from: expected one laser and one camera checkpoint, found two {m.kind} "
                 f"checkpoints ({got[m.kind][0]}, {p})")
        got[m.kind] = (p, m)
    for branch in ("laser", "camera"):
        p, m = got[branch]
        want, found = branch_fields(model.cfg, branch), branch_fields(m.cfg, branch)
        diff = [k for k in want if want[k] != found.get(k)]
        if diff:
            k = diff[0]
            fail(f"--init-from {p}: config field {k}: expected {want[k]} (the fusion model's "
                 f"--config), found {found.get(k)}")
        getattr(model, branch).load_state_dict(getattr(m, branch).state_dict(), strict=True)
        print(f"init: {branch} branch from {p}")


# ---- options -----------------------------------------------------------------------------------------

def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kind", choices=("fusion", "laser", "camera"), default=None,
                    help="model kind (default fusion)")
    ap.add_argument("--config", choices=sorted(CONFIGS), default=None,
                    help="model sizes: paper, or tiny-channels (full input size, few channels); "
                         "default paper")
    ap.add_argument("--train", nargs="+", metavar="DIR", help="training caches (fusion prep folders)")
    ap.add_argument("--val", nargs="+", metavar="DIR", help="validation caches (other sequences)")
    ap.add_argument("--out", metavar="DIR", help="checkpoints and train_log.jsonl go here")
    ap.add_argument("--epochs", type=int, default=1, help="total epochs to reach (default 1)")
    ap.add_argument("--batch-size", type=int, default=None, help="default 8")
    ap.add_argument("--lr", type=float, default=None, help="Adam learning rate (default 1e-4)")
    ap.add_argument("--beta", type=float, default=None, help="L = BCE_t + beta * BCE_r (default 1)")
    ap.add_argument("--augment", action="store_true", default=None,
                    help="training pairs at frame strides --strides (motion from the cache's poses) and "
                         "mirrored with probability 1/2 (training_data.py)")
    ap.add_argument("--strides", type=int, nargs="+", default=None, metavar="K",
                    help="frame strides of --augment (default 0 1 2)")
    ap.add_argument("--max-pairs", type=int, default=None,
                    help="train on a seeded random subset of this many pairs (0 = all)")
    ap.add_argument("--max-val-pairs", type=int, default=None,
                    help="validate on this many evenly spaced pairs (0 = all)")
    ap.add_argument("--seed", type=int, default=None, help="initialisation, subset and shuffle seed (default 0)")
    ap.add_argument("--threads", type=int, default=2, help="torch CPU threads (default 2)")
    ap.add_argument("--device", default="auto", help="auto (CUDA when available), cpu, cuda, cuda:N")
    ap.add_argument("--init-from", nargs=2, metavar=("LASER.pt", "CAMERA.pt"),
                    help="fusion only: initialise the branches from single-sensor checkpoints")
    ap.add_argument("--freeze-branches", action="store_true", default=None,
                    help="with --init-from: train the heads only (branches and their BatchNorm fixed)")
    ap.add_argument("--resume", nargs="?", const="", default=None, metavar="CKPT",
                    help="continue from CKPT (default OUT/last.pt) exactly")
    ap.add_argument("--benchmark", type=int, default=0, metavar="STEPS",
                    help="time STEPS training steps on synthetic inputs and exit")
    return ap.parse_args(argv)


def resolve_run(args, ckpt_run) -> dict:
    """The run's defining options: from the command line, else the checkpoint's (resume), else defaults."""
    run = {}
    for key, default in RUN_OPTIONS.items():
        given = getattr(args, key)
        if key in ("train", "val") and given is not None:
            given = [os.path.abspath(p) for p in given]       # resumable from another folder
        if ckpt_run is not None:
            old = ckpt_run.get(key, default)
            if given is not None and given != old:
                fail(f"--resume: option --{key.replace('_', '-')}: expected the checkpoint's {old!r} "
                     f"(a resumed run continues the same run), found {given!r}")
            run[key] = old
        else:
            run[key] = default if given is None else given
    return run


def pick_device(name: str):
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    dev = torch.device(name)
    if dev.type == "cuda" and not torch.cuda.is_available():
        fail(f"--device {name}: CUDA is not available in this torch build / machine")
    return dev


# ---- benchmark -------------------------------------------------------------------------------------

def benchmark(args, device) -> None:
    kind, cname = args.kind or "fusion", args.config or "paper"
    bs = args.batch_size or 8
    torch.manual_seed(0)
    cfg = CONFIGS[cname]()
    model = FusionV1(cfg, kind).to(device)
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    need_s, need_i = uses(kind)
    rng = np.random.default_rng(0)
    scans = torch.from_numpy(rng.uniform(0, 80, (bs, 2, cfg.laser_length)).astype(np.float32)) if need_s else None
    imgs = rng.integers(0, 256, (bs, 2, cfg.camera_height, cfg.camera_width, 3), dtype=np.uint8) if need_i else None
    rc = torch.from_numpy(rng.integers(0, cfg.rotation_classes, bs)).to(device)
    tc = torch.from_numpy(rng.integers(0, cfg.translation_classes, bs)).to(device)

    def step():
        s = scans.to(device) if scans is not None else None
        im = td.images_to_chw(imgs, device) if imgs is not None else None
        rl, tl = model(s, im)
        loss = fusion_loss(rl, tl, rc, tc)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        return loss.item()

    def sync():
        if device.type == "cuda":
            torch.cuda.synchronize()

    model.train()
    for _ in range(2):                            # warm-up (allocations, kernel selection)
        step()
    sync()
    times, cpu = [], []
    for _ in range(args.benchmark):
        t0, c0 = time.perf_counter(), time.process_time()
        step()
        sync()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    dt = float(np.median(times))                  # median: robust to a shared, noisy machine
    model.eval()
    with torch.no_grad():
        s = scans.to(device) if scans is not None else None
        im = td.images_to_chw(imgs, device) if imgs is not None else None
        model(s, im)
        sync()
        etimes = []
        for _ in range(args.benchmark):
            t1 = time.perf_counter()
            model(s, im)
            sync()
            etimes.append(time.perf_counter() - t1)
        de = float(np.median(etimes))
    threads = f"{torch.get_num_threads()} threads" if device.type == "cpu" else torch.cuda.get_device_name(device)
    params = sum(p.numel() for p in model.parameters())
    print(f"benchmark: {kind} {cname} ({params / 1e6:.2f} M parameters), batch {bs}, {device.type} "
          f"({threads}): train {bs / dt:.2f} pairs/s (median {dt:.3f} s/step of {args.benchmark}, "
          f"min {min(times):.3f}; CPU time {float(np.median(cpu)):.3f} s/step), eval {bs / de:.2f} pairs/s")


# ---- main ---------------------------------------------------------------------------------------------

def main(argv=None) -> None:
    args = parse_args(argv)
    if args.threads <= 0:
        fail(f"--threads: expected > 0, found {args.threads}")
    torch.set_num_threads(args.threads)
    device = pick_device(args.device)
    if args.benchmark:
        benchmark(args, device)
        return
    if not args.out:
        fail("--out: expected an output folder, found none")
    os.makedirs(args.out, exist_ok=True)
    last_path, best_path = os.path.join(args.out, "last.pt"), os.path.join(args.out, "best.pt")
    log_path = os.path.join(args.out, "train_log.jsonl")

    ckpt = None
    if args.resume is not None:
        rpath = args.resume or last_path
        if not os.path.isfile(rpath):
            fail(f"--resume: {rpath}: file missing (expected a checkpoint written by tools/train.py)")
        ckpt = torch.load(rpath, map_location="cpu")
        for key in ("config", "kind", "state_dict", "optimizer", "epoch", "rng", "run", "history"):
            if key not in ckpt:
                fail(f"--resume: {rpath}: checkpoint lacks the key {key!r} (expected a tools/train.py "
                     f"checkpoint with optimizer/epoch/rng/run/history; found {sorted(ckpt)})")
        if args.init_from:
            print("train: --resume: ignoring --init-from (the weights come from the checkpoint)",
                  file=sys.stderr)
    elif os.path.exists(last_path):
        fail(f"--out {args.out}: {last_path} exists (expected a new folder; pass --resume to continue)")
    run = resolve_run(args, ckpt["run"] if ckpt else None)
    for key, lo in (("batch_size", 1), ("max_pairs", 0), ("max_val_pairs", 0)):
        if run[key] < lo:
            fail(f"--{key.replace('_', '-')}: expected >= {lo}, found {run[key]}")
    if not (run["lr"] > 0):
        fail(f"--lr: expected > 0, found {run['lr']}")
    if not run["train"] or not run["val"]:
        fail("--train and --val: expected one or more cache folders each")
    if args.init_from and run["kind"] != "fusion":
        fail(f"--init-from: expected --kind fusion, found --kind {run['kind']}")
    if run["freeze_branches"] and not (args.init_from or ckpt):
        fail("--freeze-branches: expected together with --init-from (frozen random branches are useless)")
    if run["kind"] != "fusion" and run["freeze_branches"]:
        fail(f"--freeze-branches: expected --kind fusion, found --kind {run['kind']}")
    real = lambda p: os.path.realpath(p)  # noqa: E731
    shared = sorted(set(map(real, run["train"])) & set(map(real, run["val"])))
    if shared:
        fail(f"--train / --val: expected disjoint sequences, found {shared[0]} in both")
    for k in ("train", "val"):
        if len(set(map(real, run[k]))) != len(run[k]):
            fail(f"--{k}: the same cache folder is listed twice")
    # make the options visible to the epoch functions
    for k, v in run.items():
        setattr(args, k, v)

    cfg = ModelConfig.from_dict(ckpt["config"]) if ckpt else CONFIGS[run["config"]]()
    need_s, need_i = uses(run["kind"])
    try:
        train_caches = td.open_caches(run["train"], need_s, need_i, cfg)
        val_caches = td.open_caches(run["val"], need_s, need_i, cfg)
    except td.CacheError as e:
        fail(str(e))
    train_set = td.PairSet(train_caches, need_s, need_i)
    val_set = td.PairSet(val_caches, need_s, need_i)
    if run["augment"]:
        try:
            train_set.augment(tuple(run["strides"]), True, cfg)
        except td.CacheError as e:
            fail(str(e))
    train_set.subsample_random(run["max_pairs"], run["seed"])
    val_set.subsample_even(run["max_val_pairs"])
    for tag, caches, s in (("train", train_caches, train_set), ("val", val_caches, val_set)):
        names = ", ".join(f"{c.name} ({len(c.pairs)})" for c in caches)
        nolayer = sum(c.frames_without_layer for c in caches)
        print(f"{tag}: {len(s)} pairs from {names}" + (f"; {nolayer} frames without a laser layer"
                                                        if need_s and nolayer else ""))

    torch.manual_seed(run["seed"])
    model = FusionV1(cfg, run["kind"])
    if ckpt:
        model.load_state_dict(ckpt["state_dict"], strict=True)
    elif args.init_from:
        init_from(model, args.init_from)
    model.to(device)
    if run["freeze_branches"]:
        for name in ("laser", "camera"):
            for p in getattr(model, name).parameters():
                p.requires_grad_(False)
    opt = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=run["lr"])
    start, best, history = 0, math.inf, []
    if ckpt:
        opt.load_state_dict(ckpt["optimizer"])
        start, best, history = int(ckpt["epoch"]), float(ckpt["best_val_loss"]), list(ckpt["history"])
        set_rng_state(ckpt["rng"], device)
        with open(log_path, "w") as fh:          # the log as of the checkpoint (drops later epochs)
            for h in history:
                fh.write(json.dumps(h) + "\n")
        print(f"resume: epoch {start} of {args.epochs}, best val loss {best:.6g}")
    else:
        open(log_path, "w").close()
    params = sum(p.numel() for p in model.parameters())
    print(f"model: {run['kind']} {run['config']} ({params / 1e6:.2f} M parameters) on {device}"
          + (f" ({torch.get_num_threads()} threads)" if device.type == "cpu" else "")
          + f"; batch {run['batch_size']}, lr {run['lr']}, beta {run['beta']}")
    if start >= args.epochs:
        print(f"nothing to do: the checkpoint is at epoch {start}, --epochs is {args.epochs}")
        return

    for epoch in range(start + 1, args.epochs + 1):
        t0 = time.monotonic()
        tr = train_epoch(model, opt, train_set, args, epoch, device)
        t1 = time.monotonic()
        va = evaluate(model, val_set, args, epoch, device)
        t2 = time.monotonic()
        improved = va["val_loss"] < best
        best = min(best, va["val_loss"])
        rec = {"epoch": epoch, **tr, **va, "train_seconds": round(t1 - t0, 3),
               "val_seconds": round(t2 - t1, 3), "train_pairs_per_s": round(tr["train_pairs"] / max(t1 - t0, 1e-9), 3),
               "best": improved}
        history.append(rec)
        save_training_checkpoint(last_path, model, opt, epoch, best, history, run, device)
        if improved:
            save_training_checkpoint(best_path, model, opt, epoch, best, history, run, device)
        with open(log_path, "a") as fh:
            fh.write(json.dumps(rec) + "\n")
        print(f"epoch {epoch}/{args.epochs}  train {tr['train_loss']:.4f}  val {va['val_loss']:.4f}  "
              f"sigma_r {va['sigma_r_soft_deg']:.4f}/{va['sigma_r_hard_deg']:.4f} deg  "
              f"sigma_t {va['sigma_t_soft_m']:.4f}/{va['sigma_t_hard_m']:.4f} m (soft/hard)  "
              f"{t1 - t0:.1f}+{t2 - t1:.1f} s" + ("  *best" if improved else ""), flush=True)


if __name__ == "__main__":
    main()
