#!/usr/bin/env python3
"""Re-estimate a trained model's BatchNorm running statistics over training batches, with its final
weights, and write the result as a new checkpoint (the weights themselves unchanged).

    /usr/bin/python3 tools/recalibrate_batchnorm.py CKPT OUT --train CACHE [CACHE ...]
        [--batches 200] [--batch-size 32] [--strides 1 2] [--seed 0] [--threads 2]

Why (docs/training.md): the running statistics that training leaves behind are a moving average
over the last batches, taken while the weights were still changing. The engine folds them into the
convolutions, so any error in them is a fixed offset of every frame: a CNN-Laser can read the
moving frames of its own training sequences long, and statistics re-estimated over training
batches of strides 1 and 2 take most of that offset out (docs/results.md).
Here every BatchNorm layer of the branches the model has (laser, camera) is reset and then
averaged over `--batches` batches: momentum None, the cumulative mean. Each batch is drawn at
random (seeded) from the pairs train.py trains on: frame strides 1 and 2, no mirroring. Nothing else in the model runs in
training mode (the dropout stays off), and no gradient is taken.

OUT holds config, kind and state_dict, which export_weights.py and train.py --init-from read, plus
"batchnorm_recalibration": what it was estimated on. Bad input stops it with one line naming the
file and what was expected.
"""
import argparse
import dataclasses
import os
import sys

import numpy as np

from fusionpy import errors
from fusionpy import training_data as td
from fusionpy.model import load_checkpoint

TOOL = "recalibrate_batchnorm.py"


def fail(msg: str):
    errors.fail(TOOL, msg)


def batchnorm_layers(model):
    import torch
    return [m for m in model.modules() if isinstance(m, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d))]


def recalibrate(model, pairs: "td.PairSet", batches: int, batch_size: int, seed: int) -> int:
    """Reset every BatchNorm of `model` and average its statistics over `batches` random batches of
    `pairs` (drawn without replacement inside a batch). Returns the number of layers recalibrated."""
    import torch
    layers = batchnorm_layers(model)
    for m in layers:
        m.reset_running_stats()
        m.momentum = None                       # cumulative average over the batches below
    model.eval()
    for m in layers:
        m.train()
    rng = np.random.default_rng(seed)
    with torch.no_grad():
        for _ in range(batches):
            b = pairs.batch(np.sort(rng.choice(len(pairs), min(batch_size, len(pairs)), replace=False)))
            scans = torch.from_numpy(b["scans"]) if b["scans"] is not None else None
            images = td.images_to_chw(b["images"], "cpu") if b["images"] is not None else None
            model(scans, images)
    for m in layers:
        m.momentum = 0.1                        # PyTorch's default, as train.py left it
    model.eval()
    return len(layers)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoint", help="a checkpoint of tools/train.py (best.pt, last.pt)")
    ap.add_argument("out", help="the checkpoint to write (config, kind, state_dict)")
    ap.add_argument("--train", nargs="+", required=True, metavar="CACHE", help="training caches (fusion prep)")
    ap.add_argument("--batches", type=int, default=200, help="batches to average over (default 200)")
    ap.add_argument("--batch-size", type=int, default=32, help="pairs a batch (default 32, train.py's)")
    ap.add_argument("--strides", type=int, nargs="+", default=[1, 2], help="frame strides (default 1 2)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(argv)
    if args.batches < 1:
        fail(f"--batches: expected at least 1, found {args.batches}")
    if args.batch_size < 2:
        fail(f"--batch-size: expected at least 2 (BatchNorm needs a batch), found {args.batch_size}")
    if any(k < 1 for k in args.strides):
        fail(f"--strides: expected strides >= 1, found {args.strides}")
    if os.path.abspath(args.out) == os.path.abspath(args.checkpoint):
        fail(f"{args.out}: expected a new file, found the input checkpoint (it is never overwritten)")
    import torch
    torch.set_num_threads(args.threads)
    try:
        model = load_checkpoint(args.checkpoint)
    except (OSError, ValueError) as e:
        fail(f"{args.checkpoint}: cannot load the checkpoint: {e}")
    if not batchnorm_layers(model):
        fail(f"{args.checkpoint}: expected a model with BatchNorm layers, found none "
             "(trained with --laser-batchnorm off and no camera branch?)")
    need_scans, need_images = hasattr(model, "laser"), hasattr(model, "camera")
    try:
        caches = td.open_caches(args.train, need_scans, need_images, model.cfg)
        pairs = td.PairSet(caches, need_scans, need_images)
        pairs.augment(tuple(args.strides), False, model.cfg)
    except (OSError, ValueError) as e:
        fail(f"--train: {e}")
    if len(pairs) < 2:
        fail(f"--train: expected at least 2 training pairs, found {len(pairs)}")
    layers = recalibrate(model, pairs, args.batches, args.batch_size, args.seed)
    blob = {"config": dataclasses.asdict(model.cfg), "kind": model.kind,     # as train.py writes it
            "state_dict": {k: v.detach().cpu() for k, v in model.state_dict().items()},
            "batchnorm_recalibration": {"from": os.path.abspath(args.checkpoint), "caches": len(args.train),
                                        "pairs": len(pairs), "batches": args.batches,
                                        "batch_size": args.batch_size, "strides": list(args.strides),
                                        "seed": args.seed, "layers": layers}}
    tmp = args.out + ".tmp"
    torch.save(blob, tmp)
    os.replace(tmp, args.out)
    print(f"{args.out}: {layers} BatchNorm layers re-estimated over {args.batches} batches of "
          f"{args.batch_size} from {len(pairs)} pairs of {len(args.train)} caches (strides "
          f"{' '.join(map(str, args.strides))}, seed {args.seed})")


if __name__ == "__main__":
    sys.exit(main())
