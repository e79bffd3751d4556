"""Train fusion-v1 (tools/fusionpy/model.py) on `fusion prep` caches: CNN-Laser, CNN-Cam, or the fusion model.

    /usr/bin/python3 tools/train.py --kind fusion|laser|camera --config paper|quarter-camera|tiny-channels \
        --train DIR [DIR ...] --val DIR [DIR ...] --out OUT [--epochs E] [--epoch-pairs P]
        [--batch-size 32] [--lr 1e-3] [--lr-schedule cosine|constant] [--warmup-pairs 2000]
        [--weight-decay 1e-4] [--laser-batchnorm on|off] [--laser-difference-gain 16] [--dropout 0.1] [--beta 10]
        [--augment [--strides 1 2]] [--max-pairs N] [--max-val-pairs N] [--seed S] [--threads 2] [--device auto]
        [--init-from LASER.pt CAMERA.pt [--heads-from laser|camera] [--freeze-branches]] [--resume [CKPT]]
        [--warm-start CKPT [--freeze-branches]]
    /usr/bin/python3 tools/train.py --benchmark STEPS --kind K --config C [--batch-size B]

Loss L = BCE_t + beta * BCE_r over the ordinal targets of docs/spec.md §6 (model.fusion_loss). The recipe
(docs/training.md): Kaiming initialisation (model.init_weights), BatchNorm on the laser convs
(folded at export) and a difference input folded into conv1, beta 10, head dropout 0.1, AdamW at batch 32
with a linear warm-up and a cosine decay over the run, frame
strides 1 and 2 and mirroring, no stride-0 copies. The split is by sequence: each --train / --val
DIR is one cache folder (tools/fusionpy/training_data.py). The paper's two stages: train a laser and a camera
model, then `--kind fusion --init-from LASER.pt CAMERA.pt` copies their branches into the fusion
model (the heads stay random unless --heads-from).

Every epoch (one pass, or --epoch-pairs pairs) writes OUT/last.pt and, when the validation loss
improves, OUT/best.pt: the checkpoint format of tools/fusionpy/model.py ({config, kind, state_dict}, so
tools/export_weights.py reads them) plus optimizer, epoch, RNG state, history and the run's options,
so `--resume` continues exactly (the shuffle and the learning rate depend only on seed, epoch and
pairs seen; dropout's RNG state is restored). One JSON line per epoch goes to OUT/train_log.jsonl:
train/val loss, sigma_r (deg) and sigma_t (m) on validation with soft and hard decoding, pairs seen,
seconds. --epochs is the total to reach, also when resuming (the cosine schedule spans --epochs: a
resume with another --epochs reshapes what is left of it). `--benchmark` times a few training steps
on synthetic inputs (no caches) and prints pairs/s. OMP_WAIT_POLICY defaults to PASSIVE (see
below); CUDA is used when available (--device auto).

Several GPUs or nodes: the same command line under torchrun (DistributedDataParallel). N GPUs of
one node, and 2 nodes of N GPUs (the same command on each node; HOST0 is the first node's address,
JOB any id shared by the nodes):

    torchrun --standalone --nproc_per_node N tools/train.py --kind fusion ... --out OUT
    torchrun --nnodes 2 --nproc_per_node N --rdzv_backend c10d --rdzv_endpoint HOST0:29400 \
        --rdzv_id JOB tools/train.py --kind fusion ... --out OUT

(torchrun is `/usr/bin/python3 -m torch.distributed.run`; torch 1.13 under Python >= 3.11 also needs
`--redirects 2 --tee 2`, a launcher bug, see tests/train_ddp.sh.) Each process uses cuda:LOCAL_RANK
with NCCL (--device auto), or the CPU with gloo. --batch-size stays the global batch: each rank
takes its contiguous slice of every global batch of the 1-process order (PairSet.batches; a slice
may be empty), and its loss is scaled by the world size over the global batch's pair count, so
that DDP's gradient average is the 1-process gradient of the global batch, also for a short last
batch; the learning rate counts global pairs. Validation is sharded the same way and its sums
all-reduced. Rank 0 alone prints and writes OUT: checkpoints of the plain (unwrapped) model in the
format above, plus "rng_ranks", every rank's RNG state, so that --resume under torchrun with the
same number of processes continues exactly (every rank reads the checkpoint: OUT must be visible to
all nodes to resume). Differences from one process beyond float rounding: dropout (rank 0 keeps the
1-process RNG stream, rank r > 0 draws from its own, seeded by --seed and r: the same distribution,
not the same masks; --dropout 0 removes it) and BatchNorm (the camera's, and the laser's unless
--laser-batchnorm off): on CUDA it becomes SyncBatchNorm, statistics of the global batch as in one
process; on the CPU each process normalises with its own slice's statistics, because torch 1.13's
SyncBatchNorm runs on CUDA only (DDP refuses it: "SyncBatchNorm layers only work with GPU
modules"), and the running statistics saved are rank 0's. `--benchmark` is for one process only.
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
import torch.distributed as dist  # noqa: E402

from fusionpy import errors, safe_checkpoint, training_data as td  # noqa: E402
from fusionpy.model import FusionV1, ModelConfig, decode, fusion_loss, load_checkpoint, ordinal_bce  # noqa: E402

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
    camera and fusion models train for several epochs within a 2-core CPU budget. CNN-Laser, the
    256 features per sensor and the heads are the paper's. The shipped models use it (tools/train_shipped.sh)."""
    p = ModelConfig.paper()
    return dataclasses.replace(
        p, camera_convs=tuple((c // 4, k, s, pd) for c, k, s, pd in p.camera_convs))


CONFIGS = {"paper": ModelConfig.paper, "quarter-camera": quarter_camera_config,
           "tiny-channels": tiny_channels_config}


def head_bins(name: str) -> dict:
    """The ordinal heads' classes (docs/spec.md §6), as ModelConfig fields. paper: Δd 270 classes of
    1 cm over [0, 2.7) m, Δθ 112 classes of 0.1° over [-5.6°, 5.6°) (the paper's). wide: the same bin
    widths over [0, 4.0) m (145 km/h at 10 Hz, or 72 km/h across one dropped frame) and [-10°, 10°)
    (400 and 200 classes): the domain of highway drives, sharp turns and pairs across a missing frame."""
    if name == "paper":
        return dict(rotation_classes=112, rotation_lo=math.radians(-5.6), rotation_width=math.radians(0.1),
                    translation_classes=270, translation_lo=0.0, translation_width=0.01)
    if name == "wide":
        return dict(rotation_classes=200, rotation_lo=math.radians(-10.0), rotation_width=math.radians(0.1),
                    translation_classes=400, translation_lo=0.0, translation_width=0.01)
    raise ValueError(f"heads: expected paper or wide, found {name!r}")


HEADS = ("paper", "wide")

# Options that define a run; on --resume they default to the checkpoint's and must not differ.
RUN_OPTIONS = {"kind": "fusion", "config": "paper", "train": None, "val": None, "beta": 10.0,
               "lr": 1e-3, "batch_size": 32, "max_pairs": 0, "max_val_pairs": 0, "seed": 0,
               "freeze_branches": False, "augment": False, "strides": [1, 2], "mirror": True,
               "weight_decay": 1e-4, "lr_schedule": "cosine", "warmup_pairs": 2000, "epoch_pairs": 0,
               "laser_batchnorm": True, "laser_difference_gain": 16.0, "heads_from": "none", "dropout": 0.1,
               "heads": "paper"}


def fail(msg: str) -> None:
    errors.fail("train", msg)


def uses(kind: str):
    return kind in ("fusion", "laser"), kind in ("fusion", "camera")   # (scans, images)


# ---- distributed (torchrun) -----------------------------------------------------------------------

@dataclasses.dataclass
class World:
    """This process's place in a torchrun job; World() is the plain single-process run."""
    rank: int = 0
    size: int = 1
    local_rank: int = 0
    distributed: bool = False                 # under torchrun: a process group exists

    @property
    def main(self) -> bool:
        return self.rank == 0


def world_from_env() -> World:
    """torchrun sets RANK, WORLD_SIZE and LOCAL_RANK; without them: World() (no process group)."""
    keys = ("RANK", "WORLD_SIZE", "LOCAL_RANK")
    if not all(k in os.environ for k in keys):
        return World()
    try:
        rank, size, local = (int(os.environ[k]) for k in keys)
    except ValueError:
        fail(f"torchrun: expected integer {'/'.join(keys)}, found "
             f"{[os.environ[k] for k in keys]}")
    if not (0 <= rank < size and 0 <= local):
        fail(f"torchrun: expected 0 <= RANK < WORLD_SIZE, found RANK {rank}, WORLD_SIZE {size}")
    return World(rank, size, local, True)


def setup_world(args, world: World):
    """The device, and under torchrun the process group: --device auto / cuda -> cuda:LOCAL_RANK
    with NCCL when CUDA is available, else the CPU with gloo (cuda:N and cpu are taken as given)."""
    if not world.distributed:
        return pick_device(args.device)
    if args.device in ("auto", "cuda") and torch.cuda.is_available():
        if world.local_rank >= torch.cuda.device_count():
            fail(f"torchrun: LOCAL_RANK {world.local_rank}: expected < {torch.cuda.device_count()} "
                 f"(the CUDA devices of this node; lower --nproc_per_node)")
        device = torch.device("cuda", world.local_rank)
    else:
        device = pick_device(args.device)
    if device.type == "cuda":
        torch.cuda.set_device(device)
    dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    if dist.get_world_size() != world.size or dist.get_rank() != world.rank:
        fail(f"torchrun: the process group has rank {dist.get_rank()} of {dist.get_world_size()}, "
             f"the environment says {world.rank} of {world.size}")
    if not world.main:
        sys.stdout = open(os.devnull, "w")    # rank 0 alone prints (errors still go to stderr)
    return device


def all_reduce_sum(values, device, dtype=torch.float64) -> list:
    """Sum a few numbers over the ranks (the tensor lives on `device`: NCCL needs CUDA tensors)."""
    t = torch.tensor(values, dtype=dtype, device=device)
    dist.all_reduce(t)
    return t.tolist()


def rank_seed(seed: int, rank: int, epoch: int) -> int:
    """The torch seed of rank > 0's dropout stream (rank 0 keeps the single-process stream)."""
    return int(np.random.SeedSequence([seed, rank, epoch, 0xD7A9]).generate_state(1)[0])


# ---- progress ----------------------------------------------------------------------------------

class Progress:
    """A plain-text bar on stderr: redrawn in place on a terminal, a line per ~10 % otherwise."""

    def __init__(self, label: str, total: int, enabled: bool = True):
        self.label, self.total = label, max(total, 1)
        self.enabled = enabled                    # False on the ranks > 0 of a torchrun job
        self.tty = sys.stderr.isatty()
        self.start = time.monotonic()
        self.next_line = 0.1

    def update(self, done: int, pairs: int, loss: float) -> None:
        if not self.enabled:
            return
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


def learning_rate(args, pairs_seen: int, total_pairs: int) -> float:
    """--lr after `pairs_seen` training pairs: linear warm-up over --warmup-pairs, then constant or a
    cosine decay to 0 at `total_pairs` (--epochs x pairs per epoch). A function of the pair count
    only, so a resumed run follows the same schedule."""
    lr = args.lr
    if args.warmup_pairs > 0:
        lr *= min(1.0, (pairs_seen + 1) / args.warmup_pairs)
    if args.lr_schedule == "cosine" and total_pairs > 0:
        lr *= 0.5 * (1.0 + math.cos(math.pi * min(1.0, pairs_seen / total_pairs)))
    return lr


def train_epoch(model, opt, data: td.PairSet, args, epoch: int, device, world: World = None) -> dict:
    """One epoch of steps on global batches of --batch-size pairs. Under torchrun `model` is the
    DistributedDataParallel wrapper and each rank runs its slice of every global batch; the
    pair counts (losses, learning rate) are global."""
    world = world or World()
    plain = model.module if isinstance(model, torch.nn.parallel.DistributedDataParallel) else model
    set_train_mode(plain, args.freeze_branches)
    per_epoch = data.epoch_size(args.epoch_pairs)
    prog = Progress(f"epoch {epoch} train", math.ceil(per_epoch / args.batch_size), world.main)
    tot = tot_t = tot_r = 0.0
    n = 0
    seen = (epoch - 1) * per_epoch
    for b, batch in enumerate(data.batches(args.batch_size, True, args.seed, epoch, args.epoch_pairs,
                                           world.rank, world.size), 1):
        lr = learning_rate(args, seen + n, args.epochs * per_epoch)
        for group in opt.param_groups:
            group["lr"] = lr
        scans, images, rc, tc = to_device(batch, device)
        k = batch["global_pairs"]                 # this rank holds len(rc) of them, maybe none
        rl, tl = model(scans, images)
        bce_t, bce_r = ordinal_bce(tl, tc, k), ordinal_bce(rl, rc, k)   # shares of the batch means
        loss = bce_t + args.beta * bce_r
        opt.zero_grad(set_to_none=True)
        # DDP averages the ranks' gradients; x world size makes that their sum: the gradient of the
        # global batch's mean loss, also when the slices differ in size (a short last batch)
        (loss * world.size if world.distributed else loss).backward()
        opt.step()
        if world.distributed:
            part = torch.stack([loss.detach(), bce_t.detach(), bce_r.detach()]).double()
            dist.all_reduce(part)
            v, v_t, v_r = part.tolist()
        else:
            v, v_t, v_r = loss.item(), bce_t.item(), bce_r.item()
        tot += v * k
        tot_t += v_t * k
        tot_r += v_r * k
        n += k
        prog.update(b, n, tot / n)
    if not math.isfinite(tot):
        fail(f"epoch {epoch}: the training loss is not finite ({tot}); lower --lr")
    return {"train_loss": tot / n, "train_bce_t": tot_t / n, "train_bce_r": tot_r / n, "train_pairs": n,
            "pairs_seen": seen + n, "lr_end": lr}


@torch.no_grad()
def evaluate(model, data: td.PairSet, args, epoch: int, device, world: World = None) -> dict:
    """Validation metrics of the plain (unwrapped) model. Under torchrun each rank evaluates its
    slices of the batches and the sums are all-reduced: every rank gets the 1-process metrics."""
    world = world or World()
    model.eval()
    cfg = model.cfg
    prog = Progress(f"epoch {epoch} val  ", data.num_batches(args.batch_size), world.main)
    tot = tot_t = tot_r = 0.0
    err = {"sigma_r_soft_deg": 0.0, "sigma_r_hard_deg": 0.0, "sigma_t_soft_m": 0.0, "sigma_t_hard_m": 0.0}
    # Signed mean errors of the soft decoding: the per-frame bias that integration turns into drift
    # (all pairs, and the heading on straight moving pairs: |delta_theta| < 0.002 rad, delta_d > 0.3 m).
    bias = {"bias_r_soft_deg": 0.0, "bias_t_soft_m": 0.0, "bias_r_straight_deg": 0.0, "straight_pairs": 0.0}
    n = 0
    for b, batch in enumerate(data.batches(args.batch_size, False, args.seed, epoch, 0,
                                           world.rank, world.size), 1):
        if len(batch["rotation_class"]) == 0:     # this rank's slice is empty (torchrun)
            prog.update(b, n, tot / max(n, 1))
            continue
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
            if soft:
                straight = (dtheta.abs() < 0.002) & (dd > 0.3)
                bias["bias_r_soft_deg"] += math.degrees((th - dtheta).sum().item())
                bias["bias_t_soft_m"] += (d - dd).sum().item()
                bias["bias_r_straight_deg"] += math.degrees((th - dtheta)[straight].sum().item())
                bias["straight_pairs"] += float(straight.sum().item())
        n += k
        prog.update(b, n, tot / n)
    if world.distributed:
        names, bias_names = list(err), list(bias)
        sums = all_reduce_sum([tot, tot_t, tot_r, n] + [err[k] for k in names] + [bias[k] for k in bias_names], device)
        tot, tot_t, tot_r, n = sums[0], sums[1], sums[2], int(round(sums[3]))
        err = dict(zip(names, sums[4:4 + len(names)]))
        bias = dict(zip(bias_names, sums[4 + len(names):]))
    out = {"val_loss": tot / n, "val_bce_t": tot_t / n, "val_bce_r": tot_r / n, "val_pairs": n}
    out.update({k: v / n for k, v in err.items()})
    out["bias_r_soft_deg"] = bias["bias_r_soft_deg"] / n
    out["bias_t_soft_m"] = bias["bias_t_soft_m"] / n
    out["straight_pairs"] = int(round(bias["straight_pairs"]))
    out["bias_r_straight_deg"] = bias["bias_r_straight_deg"] / max(bias["straight_pairs"], 1.0)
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


def gather_rng(device, world: World):
    """Under torchrun: every rank's RNG state, by rank (a collective: all ranks call it); else None."""
    if not world.distributed:
        return None
    states = [None] * world.size
    dist.all_gather_object(states, rng_state(device))
    return states


def restore_rng(ckpt: dict, device, world: World, seed: int) -> None:
    """--resume: rank 0 (or the single process) takes the checkpoint's "rng"; rank r > 0 its
    "rng_ranks"[r] when the checkpoint was written by as many processes, else a fresh stream (then
    dropout draws differ from an uninterrupted run: an exact resume needs the same process count)."""
    ranks = ckpt.get("rng_ranks")
    if world.main:
        set_rng_state(ckpt["rng"], device)
    elif ranks is not None and len(ranks) == world.size:
        set_rng_state(ranks[world.rank], device)
    else:
        torch.manual_seed(rank_seed(seed, world.rank, int(ckpt["epoch"])))
    written = len(ranks) if ranks is not None else 1
    if written != world.size and world.size > 1 and world.main:
        print(f"train: --resume: the checkpoint was written by {written} process(es), this run has "
              f"{world.size}: the ranks > 0 draw new dropout streams (exact only with dropout 0)",
              file=sys.stderr)


def save_training_checkpoint(path: str, model, opt, epoch: int, best: float, history: list,
                             run: dict, device, rng_ranks=None) -> None:
    """model: the plain module (never the DDP wrapper), so state_dict keys are tools/fusionpy/model.py's.
    rng_ranks: under torchrun, gather_rng's list (saved as "rng_ranks"; "rng" stays rank 0's)."""
    state = {k: v.detach().cpu() for k, v in model.state_dict().items()}
    blob = {"config": dataclasses.asdict(model.cfg), "kind": model.kind, "state_dict": state,
            "train_version": CHECKPOINT_TRAIN_VERSION, "optimizer": opt.state_dict(), "epoch": epoch,
            "best_val_loss": best, "history": history, "run": run, "rng": rng_state(device)}
    if rng_ranks is not None:
        blob["rng_ranks"], blob["world_size"] = rng_ranks, len(rng_ranks)
    tmp = path + ".tmp"
    torch.save(blob, tmp)
    os.replace(tmp, path)


def branch_fields(cfg: ModelConfig, branch: str) -> dict:
    d = dataclasses.asdict(cfg)
    return {k: v for k, v in d.items() if k.startswith(branch + "_")}


def warm_start(model: FusionV1, path: str) -> None:
    """Copy every weight of a checkpoint of the same kind and config into a new run's model."""
    try:
        m = load_checkpoint(path)
    except (OSError, RuntimeError, ValueError, KeyError) as e:
        fail(f"--warm-start {path}: cannot load the checkpoint: {e}")
    if m.kind != model.kind:
        fail(f"--warm-start {path}: field kind: expected {model.kind!r} (--kind), found {m.kind!r}")
    want, found = dataclasses.asdict(model.cfg), dataclasses.asdict(m.cfg)
    diff = [k for k in want if k != "dropout" and want[k] != found.get(k)]
    if diff:
        k = diff[0]
        fail(f"--warm-start {path}: config field {k}: expected {want[k]} (this run's --config and "
             f"options), found {found.get(k)}")
    model.load_state_dict(m.state_dict(), strict=True)


def init_from(model: FusionV1, paths, heads_from: str = "none") -> None:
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
    if heads_from != "none":
        init_heads(model, got[heads_from][1], heads_from)
        print(f"init: heads from {got[heads_from][0]} ({heads_from} features weighted as there, "
              f"the other sensor's by 0: the fusion model starts as the {heads_from} model)")


def init_heads(model: FusionV1, single: FusionV1, branch: str) -> None:
    """Copy a single-sensor model's heads into the fusion heads: the first Linear's columns of that
    sensor's features get its weights, the other sensor's columns 0 (fusion features are [camera,
    laser], docs/spec.md §5). In eval mode the fusion model then gives the single-sensor model's outputs."""
    cam = model.cfg.camera_features
    cols = slice(cam, None) if branch == "laser" else slice(0, cam)
    with torch.no_grad():
        for head in ("head_rotation", "head_translation"):
            dst, src = getattr(model, head), getattr(single, head)
            dst.fc1.weight.zero_()
            dst.fc1.weight[:, cols] = src.fc1.weight
            dst.fc1.bias.copy_(src.fc1.bias)
            dst.fc2.load_state_dict(src.fc2.state_dict())


# ---- options -----------------------------------------------------------------------------------------

def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kind", choices=("fusion", "laser", "camera"), default=None,
                    help="model kind (default fusion): laser and camera first, then fusion from them "
                         "(--init-from)")
    ap.add_argument("--config", choices=sorted(CONFIGS), default=None,
                    help="model sizes (default paper): paper for the full network, quarter-camera to train "
                         "the camera within a CPU budget (the shipped models), tiny-channels for smoke tests")
    ap.add_argument("--train", nargs="+", metavar="DIR",
                    help="training caches (fusion prep folders, one per sequence): needed by every run but "
                         "--benchmark")
    ap.add_argument("--val", nargs="+", metavar="DIR",
                    help="validation caches (other sequences than --train): needed by every run but "
                         "--benchmark; they choose best.pt")
    ap.add_argument("--out", metavar="DIR",
                    help="folder for the checkpoints and train_log.jsonl: a new one, or the run's own with --resume")
    ap.add_argument("--epochs", type=int, default=1,
                    help="total epochs to reach, also when resuming (default 1): raise it to train longer or "
                         "to extend a finished run with --resume")
    ap.add_argument("--batch-size", type=int, default=None,
                    help="pairs per global batch (default 32, the recipe's; 8 with --benchmark): lower it when "
                         "a batch does not fit in memory")
    ap.add_argument("--lr", type=float, default=None,
                    help="peak AdamW learning rate (default 1e-3): lower for a warm start or a fusion run "
                         "(the shipped recipe's 5e-4, 2.5e-4, 3e-4)")
    ap.add_argument("--weight-decay", type=float, default=None,
                    help="AdamW weight decay (default 1e-4, the recipe's): change it only to study regularisation")
    ap.add_argument("--lr-schedule", choices=("cosine", "constant"), default=None,
                    help="after the warm-up: cosine (default) decays to 0 at the last epoch; constant when the "
                         "rate must not depend on --epochs (comparing runs step by step)")
    ap.add_argument("--warmup-pairs", type=int, default=None,
                    help="linear learning-rate warm-up over this many pairs (default 2000): lower it for a run "
                         "of fewer pairs, 0 for none")
    ap.add_argument("--epoch-pairs", type=int, default=None,
                    help="pairs per epoch, drawn from a seeded stream of shuffles (default 0: one pass): set it "
                         "to validate and checkpoint more often than once a pass over large caches")
    ap.add_argument("--laser-batchnorm", choices=("on", "off"), default=None,
                    help="BatchNorm1d after each laser conv, folded into it at export (default on); off to "
                         "train the paper's CNN-Laser")
    ap.add_argument("--dropout", type=float, default=None, metavar="P",
                    help="dropout probability in the heads, training only (default 0.1): 0.5 to train the "
                         "paper's, 0 when a torchrun run must match one process (see the module docstring)")
    ap.add_argument("--laser-difference-gain", type=float, default=None, metavar="G",
                    help="conv1 sees [s_{t-1}, G (s_t - s_{t-1})], folded into it at export (default 16); 0 to "
                         "train the paper's input [s_{t-1}, s_t]")
    ap.add_argument("--heads", choices=HEADS, default=None,
                    help="the heads' classes (default paper: Δd over [0, 2.7) m, Δθ over ±5.6°, the "
                         "paper's); wide: [0, 4.0) m and ±10° at the same 1 cm and 0.1° bins, for data "
                         "that reaches highway speeds, sharp turns and pairs across a dropped frame")
    ap.add_argument("--heads-from", choices=("none", "laser", "camera"), default=None,
                    help="with --init-from: start the fusion heads from that single-sensor model's heads "
                         "(the other sensor's inputs weighted 0), so that fusion starts where that model "
                         "is (default none: random heads, the paper's)")
    ap.add_argument("--beta", type=float, default=None,
                    help="L = BCE_t + beta * BCE_r (default 10; the paper's Eq. 4 leaves beta open): change it "
                         "to weigh rotation against translation otherwise")
    ap.add_argument("--augment", action="store_true", default=None,
                    help="training pairs at frame strides --strides (motion from the cache's poses) and "
                         "mirrored with probability 1/2 (fusionpy/training_data.py): for every run but smoke "
                         "tests (the recipe's)")
    ap.add_argument("--mirror", choices=("on", "off"), default=None,
                    help="with --augment: mirror pairs left-right with probability 1/2 (default on); off when "
                         "the caches hold mirrored trajectories (tools/make_kitti_split.sh's mirrored-*), since "
                         "a mirrored pair sweeps its laser the other way and drives on the other side")
    ap.add_argument("--strides", type=int, nargs="+", default=None, metavar="K",
                    help="with --augment: the frame strides, each >= 1 (default 1 2, the recipe's); others to "
                         "train on other motions per pair than the caches' own")
    ap.add_argument("--max-pairs", type=int, default=None,
                    help="train on a seeded random subset of this many pairs (0 = all): for learning curves "
                         "and quick runs")
    ap.add_argument("--max-val-pairs", type=int, default=None,
                    help="validate on this many evenly spaced pairs (0 = all): when validation takes too long "
                         "(the camera's forward pass)")
    ap.add_argument("--seed", type=int, default=None,
                    help="initialisation, subset and shuffle seed (default 0): change it to repeat a run with "
                         "other draws")
    ap.add_argument("--threads", type=int, default=2,
                    help="torch CPU threads (default 2): the cores the run may have (1 each when two runs share "
                         "2 cores)")
    ap.add_argument("--device", default="auto",
                    help="auto (default: CUDA when available); cpu, cuda or cuda:N to choose the device")
    ap.add_argument("--init-from", nargs=2, metavar=("LASER.pt", "CAMERA.pt"),
                    help="with --kind fusion: initialise the branches from single-sensor checkpoints (the "
                         "paper's second stage)")
    ap.add_argument("--warm-start", metavar="CKPT", default=None,
                    help="to go on training a model on more data: start from the weights of CKPT (same kind "
                         "and config) with a new optimiser and schedule; it is validated first, as epoch 0")
    ap.add_argument("--freeze-branches", action="store_true", default=None,
                    help="with --init-from or --warm-start: train the heads only (branches and their BatchNorm "
                         "fixed), when the fusion caches are too few to retrain the branches, or to change "
                         "the heads of a model without moving its features")
    ap.add_argument("--resume", nargs="?", const="", default=None, metavar="CKPT",
                    help="after an interruption, or to extend --epochs: continue from CKPT (default "
                         "OUT/last.pt) exactly")
    ap.add_argument("--stop-after-epoch", type=int, default=0, metavar="E",
                    help="to split a run over sessions: stop after epoch E, as an interruption would (--epochs "
                         "still sets the schedule; --resume continues)")
    ap.add_argument("--benchmark", type=int, default=0, metavar="STEPS",
                    help="to measure training speed on this machine: time STEPS training steps on synthetic "
                         "inputs, print pairs/s and exit")
    return ap.parse_args(argv)


def resolve_run(args, ckpt_run) -> dict:
    """The run's defining options: from the command line, else the checkpoint's (resume), else defaults."""
    run = {}
    for key, default in RUN_OPTIONS.items():
        given = getattr(args, key)
        if key in ("laser_batchnorm", "mirror") and given is not None:
            given = given == "on"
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
    try:
        train_main(argv)
    finally:                                  # torchrun: leave the process group cleanly
        if dist.is_available() and dist.is_initialized():
            dist.destroy_process_group()


def train_main(argv=None) -> None:
    args = parse_args(argv)
    if args.threads <= 0:
        fail(f"--threads: expected > 0, found {args.threads}")
    torch.set_num_threads(args.threads)
    world = world_from_env()
    if args.benchmark and world.distributed:
        fail("--benchmark: expected a plain run (one process), found a torchrun job")
    device = setup_world(args, world)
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
        try:
            ckpt = safe_checkpoint.load(rpath)
        except safe_checkpoint.CheckpointError as e:
            fail(f"--resume: {e}")
        for key in ("config", "kind", "state_dict", "optimizer", "epoch", "rng", "run", "history"):
            if key not in ckpt:
                fail(f"--resume: {rpath}: checkpoint lacks the key {key!r} (expected a tools/train.py "
                     f"checkpoint with optimizer/epoch/rng/run/history; found {sorted(ckpt)})")
        if (args.init_from or args.warm_start) and world.main:
            print("train: --resume: ignoring --init-from / --warm-start (the weights come from the "
                  "checkpoint)", file=sys.stderr)
    elif os.path.exists(last_path):
        fail(f"--out {args.out}: {last_path} exists (expected a new folder; pass --resume to continue)")
    run = resolve_run(args, ckpt["run"] if ckpt else None)
    for key, lo in (("batch_size", 1), ("max_pairs", 0), ("max_val_pairs", 0), ("warmup_pairs", 0),
                    ("epoch_pairs", 0)):
        if run[key] < lo:
            fail(f"--{key.replace('_', '-')}: expected >= {lo}, found {run[key]}")
    if not (run["lr"] > 0):
        fail(f"--lr: expected > 0, found {run['lr']}")
    if not (run["weight_decay"] >= 0):
        fail(f"--weight-decay: expected >= 0, found {run['weight_decay']}")
    if not (0 <= run["dropout"] < 1):
        fail(f"--dropout: expected 0 <= P < 1, found {run['dropout']}")
    if run["heads_from"] != "none" and not (args.init_from or ckpt):
        fail(f"--heads-from {run['heads_from']}: expected together with --init-from")
    if not run["train"] or not run["val"]:
        fail("--train and --val: expected one or more cache folders each")
    if args.warm_start and args.init_from:
        fail("--warm-start: expected without --init-from (it sets all the weights)")
    if args.init_from and run["kind"] != "fusion":
        fail(f"--init-from: expected --kind fusion, found --kind {run['kind']}")
    if run["freeze_branches"] and not (args.init_from or args.warm_start or ckpt):
        fail("--freeze-branches: expected together with --init-from or --warm-start (frozen random branches "
             "are useless)")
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

    try:
        cfg = ModelConfig.from_dict(ckpt["config"]) if ckpt else \
            dataclasses.replace(CONFIGS[run["config"]](), laser_batchnorm=run["laser_batchnorm"],
                                laser_difference_gain=run["laser_difference_gain"], dropout=run["dropout"],
                                **head_bins(run["heads"]))
    except ValueError as e:
        fail(f"--resume: {args.resume or last_path}: {e}")
    need_s, need_i = uses(run["kind"])
    try:
        train_caches = td.open_caches(run["train"], need_s, need_i, cfg)
        val_caches = td.open_caches(run["val"], need_s, need_i, cfg)
    except td.CacheError as e:
        fail(str(e))
    if need_s:
        # One input for one model: a network learns either the layer or the terrain-free layer
        # (fusion prep --scan), and the Odometer feeds it one of them (OdometerConfig::network_scan).
        scans = {c.scan for c in train_caches + val_caches}
        if len(scans) > 1:
            by_scan = {k: [c.path for c in train_caches + val_caches if c.scan == k][0] for k in sorted(scans)}
            fail("--train / --val: expected caches of one laser scan (meta.json laser.scan), found "
                 + " and ".join(f"{k} ({p}, ...)" for k, p in by_scan.items()))
        print(f"laser scan of the caches: {scans.pop()}")
    train_set = td.PairSet(train_caches, need_s, need_i)
    val_set = td.PairSet(val_caches, need_s, need_i)
    if run["augment"]:
        try:
            train_set.augment(tuple(run["strides"]), run["mirror"], cfg)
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
        init_from(model, args.init_from, run["heads_from"])
    elif args.warm_start:
        warm_start(model, args.warm_start)
    warm = bool(args.warm_start) and not ckpt
    model.to(device)
    if run["freeze_branches"]:
        for name in ("laser", "camera"):
            if hasattr(model, name):
                for p in getattr(model, name).parameters():
                    p.requires_grad_(False)
    opt = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=run["lr"],
                            weight_decay=run["weight_decay"])
    start, best, history = 0, math.inf, []
    if ckpt:
        opt.load_state_dict(ckpt["optimizer"])
        start, best, history = int(ckpt["epoch"]), float(ckpt["best_val_loss"]), list(ckpt["history"])
        restore_rng(ckpt, device, world, run["seed"])
        if world.main:
            with open(log_path, "w") as fh:      # the log as of the checkpoint (drops later epochs)
                for h in history:
                    fh.write(json.dumps(h) + "\n")
        print(f"resume: epoch {start} of {args.epochs}, best val loss {best:.6g}")
    else:
        if world.main:
            open(log_path, "w").close()
        else:                                    # the same weights, but its own dropout stream
            torch.manual_seed(rank_seed(run["seed"], world.rank, 0))
    step_model = model                           # what runs the training steps
    if world.distributed:
        if device.type == "cuda":                # BatchNorm statistics over the global batch
            model = torch.nn.SyncBatchNorm.convert_sync_batchnorm(model)   # same parameters, keys
        step_model = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[device.index] if device.type == "cuda" else None)
    params = sum(p.numel() for p in model.parameters())
    print(f"model: {run['kind']} {run['config']} ({params / 1e6:.2f} M parameters) on {device}"
          + (f" ({torch.get_num_threads()} threads)" if device.type == "cpu" else "")
          + f"; batch {run['batch_size']}, lr {run['lr']} ({run['lr_schedule']}, warm-up "
            f"{run['warmup_pairs']} pairs), weight decay {run['weight_decay']}, beta {run['beta']}, "
            f"{train_set.epoch_size(run['epoch_pairs'])} pairs per epoch"
          + (f"; torchrun: {world.size} processes ({dist.get_backend()}), each a slice of every "
             f"batch" + ("" if device.type == "cuda" else ", BatchNorm statistics per process")
             if world.distributed else ""))
    if start >= args.epochs:
        print(f"nothing to do: the checkpoint is at epoch {start}, --epochs is {args.epochs}")
        return

    if start == 0 and (run["heads_from"] != "none" or warm):
        # The initial model is the single-sensor model (--heads-from) or the warm start: it is a
        # candidate too, so that best.pt is never worse on validation than where the run started.
        va = evaluate(model, val_set, args, 0, device, world)
        best = va["val_loss"]
        rng_ranks = gather_rng(device, world)
        if world.main:
            save_training_checkpoint(best_path, model, opt, 0, best, history, run, device, rng_ranks)
        what = "the warm start" if warm else f"the {run['heads_from']} model's heads"
        print(f"epoch 0 (initial: {what})  val {va['val_loss']:.4f}  "
              f"sigma_r {va['sigma_r_soft_deg']:.4f}/{va['sigma_r_hard_deg']:.4f} deg  "
              f"sigma_t {va['sigma_t_soft_m']:.4f}/{va['sigma_t_hard_m']:.4f} m (soft/hard)  "
              f"bias {va['bias_r_soft_deg']:+.4f} deg {va['bias_t_soft_m']:+.4f} m, straight {va['bias_r_straight_deg']:+.4f} deg  *best",
              flush=True)

    for epoch in range(start + 1, args.epochs + 1):
        if args.stop_after_epoch and epoch > args.stop_after_epoch:
            break
        t0 = time.monotonic()
        tr = train_epoch(step_model, opt, train_set, args, epoch, device, world)
        t1 = time.monotonic()
        va = evaluate(model, val_set, args, epoch, device, world)
        t2 = time.monotonic()
        improved = va["val_loss"] < best
        best = min(best, va["val_loss"])
        elapsed = (history[-1]["elapsed_seconds"] if history else 0.0) + (t2 - t0)
        rec = {"epoch": epoch, **tr, **va, "train_seconds": round(t1 - t0, 3), "elapsed_seconds": round(elapsed, 3),
               "train_set_pairs": len(train_set),
               "val_seconds": round(t2 - t1, 3), "train_pairs_per_s": round(tr["train_pairs"] / max(t1 - t0, 1e-9), 3),
               "best": improved}
        history.append(rec)
        rng_ranks = gather_rng(device, world)    # torchrun: a collective, every rank takes part
        if world.main:                           # rank 0 alone writes
            save_training_checkpoint(last_path, model, opt, epoch, best, history, run, device, rng_ranks)
            if improved:
                save_training_checkpoint(best_path, model, opt, epoch, best, history, run, device,
                                         rng_ranks)
            with open(log_path, "a") as fh:
                fh.write(json.dumps(rec) + "\n")
        print(f"epoch {epoch}/{args.epochs}  train {tr['train_loss']:.4f}  val {va['val_loss']:.4f}  "
              f"sigma_r {va['sigma_r_soft_deg']:.4f}/{va['sigma_r_hard_deg']:.4f} deg  "
              f"sigma_t {va['sigma_t_soft_m']:.4f}/{va['sigma_t_hard_m']:.4f} m (soft/hard)  "
              f"bias {va['bias_r_soft_deg']:+.4f} deg {va['bias_t_soft_m']:+.4f} m, straight {va['bias_r_straight_deg']:+.4f} deg  "
              f"{t1 - t0:.1f}+{t2 - t1:.1f} s" + ("  *best" if improved else ""), flush=True)


if __name__ == "__main__":
    main()
