#!/usr/bin/env bash
# tools/train.py under torchrun (DistributedDataParallel, gloo on the CPU) against one process, on
# the tiny synthetic caches of tests/train_caches.py: --kind laser --config tiny-channels
# --laser-batchnorm off --dropout 0 (no per-process BatchNorm statistics or dropout masks), 13
# training pairs in global batches of 4 (4, 4, 4, 1: the last one leaves rank 0 an empty slice), 7
# validation pairs, a warm-up over 20 pairs (the learning rate must count global pairs).
#   1. one process and 2 processes (torchrun --standalone --nproc_per_node 2), 2 epochs each: the
#      final weights agree within 1e-5 of each tensor's scale, the logged train and val losses,
#      sigmas, pair counts and learning rates agree, rank 0 alone printed, the checkpoints hold the
#      plain model's state_dict (tools/fusionpy/model.py's keys and loader) and every rank's RNG state;
#   2. a 2-process run of 1 epoch resumed under torchrun to epoch 2 ends where the uninterrupted
#      2-process run does;
#   3. the gradients of train.train_epoch itself, recorded per global batch by a non-stepping
#      optimizer, under DDP equal the 1-process ones (Adam hides a wrong gradient scale, so this
#      checks the loss scaling directly), and PairSet.batches' slices partition every batch.
# Usage: tests/train_ddp.sh [TMPDIR]   Exit 77 (skip) when /usr/bin/python3 has no torch.distributed.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/torch_test_env.sh"
skip_unless_python "import torch.distributed as d; assert d.is_available() and d.is_gloo_available()" \
  "import torch with torch.distributed (gloo)"
make_work train_ddp "${1:-}"
export OMP_NUM_THREADS=1
start=$(date +%s%N)

"$py" "$here/train_caches.py" "$work"        # c00: 16 training pairs, c07: 8 validation pairs

run=(--kind laser --config tiny-channels --laser-batchnorm off --dropout 0 --train "$work/c00"
     --val "$work/c07" --batch-size 4 --max-pairs 13 --max-val-pairs 7 --warmup-pairs 20
     --lr-schedule constant --seed 5)
# torchrun of torch 1.13 under Python >= 3.11 fails in its default --redirects/--tee ("0": an
# IntFlag zero that 3.11 no longer iterates); redirecting the workers' stderr to a log (teed to the
# console) avoids it. --monitor_interval 1: the agent notices the end sooner than its default 5 s.
launch=(--standalone --nproc_per_node 2 --monitor_interval 1)
if ! "$py" -c "from torch.distributed.elastic.multiprocessing.api import Std, to_map; to_map(Std.from_str('0'), 1)" 2>/dev/null; then
  launch+=(--redirects 2 --tee 2 --log_dir "$work/torchrun_logs")
fi
one() { "$py" "$tools/train.py" --threads 1 --device cpu "$@"; }
two() { "$py" -m torch.distributed.run "${launch[@]}" "$tools/train.py" --threads 1 --device cpu "$@"; }

echo "== 1 process, 2 epochs"
one "${run[@]}" --epochs 2 --out "$work/one" 2>/dev/null
echo "== 2 processes (torchrun), 2 epochs"
two "${run[@]}" --epochs 2 --out "$work/two" > "$work/two.stdout" 2>/dev/null || { cat "$work/two.stdout"; exit 1; }
cat "$work/two.stdout"
echo "== 2 processes, 1 epoch, then --resume to epoch 2"
two "${run[@]}" --epochs 1 --out "$work/res" > /dev/null 2>&1
cp "$work/res/last.pt" "$work/res_epoch1.pt"
two --epochs 2 --out "$work/res" --resume > /dev/null 2>&1


PYTHONPATH="$tools" "$py" - "$work" "$tools" <<'EOF'
import json, sys
import torch
work, tools = sys.argv[1], sys.argv[2]
from fusionpy.model import FusionV1, load_checkpoint
TOL = 1e-5

from fusionpy import safe_checkpoint
def ck(p): return safe_checkpoint.load(p)
def log(d): return [json.loads(l) for l in open(f"{work}/{d}/train_log.jsonl")]

def max_rel_diff(a, b, what):
    assert list(a) == list(b), f"{what}: the state_dict keys differ"
    worst = 0.0
    for k in a:
        if not a[k].is_floating_point():
            assert torch.equal(a[k], b[k]), f"{what}: {k} differs"
            continue
        worst = max(worst, (a[k] - b[k]).abs().max().item() / max(a[k].abs().max().item(), 1e-12))
    return worst

one, two, res, ep1 = (ck(f"{work}/{p}") for p in ("one/last.pt", "two/last.pt", "res/last.pt", "res_epoch1.pt"))
plain = FusionV1(load_checkpoint(f"{work}/two/last.pt").cfg, "laser").state_dict()
assert list(two["state_dict"]) == list(plain) == list(one["state_dict"]), "checkpoint keys are not the plain model's"
assert two["world_size"] == 2 and len(two["rng_ranks"]) == 2 and "rng_ranks" not in one
assert torch.equal(two["rng_ranks"][0]["torch"], two["rng"]["torch"])
assert not torch.equal(two["rng_ranks"][0]["torch"], two["rng_ranks"][1]["torch"]), "ranks share one RNG stream"
assert two["config"]["dropout"] == 0.0 and two["run"]["dropout"] == 0.0

d12 = max_rel_diff(one["state_dict"], two["state_dict"], "1 vs 2 processes")
moved = max_rel_diff(ep1["state_dict"], two["state_dict"], "epoch 1 vs 2")
dres = max_rel_diff(two["state_dict"], res["state_dict"], "resumed vs uninterrupted")
print(f"weights: 1 vs 2 processes max difference {d12:.2e} of each tensor's scale; resumed vs "
      f"uninterrupted (2 processes) {dres:.2e}; epoch 2 moved them by up to {moved:.2e}")
assert d12 <= TOL, f"2-process weights differ from 1-process ones by {d12:.3g} (> {TOL})"
assert dres <= TOL, f"the resumed 2-process run differs from the uninterrupted one by {dres:.3g}"
assert moved > 100 * TOL, f"training hardly moved the weights ({moved:.3g}): the comparison is void"

lo, lt, lr = log("one"), log("two"), log("res")
assert [r["epoch"] for r in lo] == [r["epoch"] for r in lt] == [r["epoch"] for r in lr] == [1, 2]
for a, b, c in zip(lo, lt, lr):
    for k in ("train_pairs", "pairs_seen", "val_pairs", "lr_end"):
        assert a[k] == b[k] == c[k], (k, a[k], b[k], c[k])
    for k in ("train_loss", "train_bce_t", "train_bce_r", "val_loss", "val_bce_t", "val_bce_r",
              "sigma_r_soft_deg", "sigma_t_soft_m", "sigma_r_hard_deg", "sigma_t_hard_m"):
        # hard decoding thresholds logits at 0: a rounding-level change may move one pair a bin
        slack = {"sigma_r_hard_deg": 0.1, "sigma_t_hard_m": 0.01}.get(k, 0.0) / a["val_pairs"]
        for x, tag in ((b[k], "2 processes"), (c[k], "resumed")):
            assert abs(a[k] - x) <= 1e-6 * max(abs(a[k]), 1e-3) + slack * 1.001, \
                f"epoch {a['epoch']} {k}: 1 process {a[k]!r}, {tag} {x!r}"
print("logs: train/val losses, sigmas, pair counts and learning rates agree (val loss "
      + ", ".join(f"{a['val_loss']:.6f}/{b['val_loss']:.6f}" for a, b in zip(lo, lt)) + ")")
EOF
lines=$(grep -c "^epoch [0-9]*/2 " "$work/two.stdout" || true)
[ "$lines" = 2 ] || { echo "FAIL: expected 2 epoch lines from rank 0 alone, found $lines"; cat "$work/two.stdout"; exit 1; }
echo "== gradients of train_epoch per global batch: 2 processes (DDP) vs 1"
cat > "$work/grad_check.py" <<'EOF'
import os, sys
import numpy as np
import torch
import torch.distributed as dist
work, tools = sys.argv[1], sys.argv[2]
import train
from fusionpy import training_data as td
from fusionpy.model import FusionV1

class Recorder:
    """An optimizer that records the gradients and never steps: every batch sees the same weights."""
    def __init__(self, params):
        self.params, self.param_groups, self.grads = list(params), [{"lr": 0.0}], []
    def zero_grad(self, set_to_none=True):
        for p in self.params:
            p.grad = None
    def step(self):
        self.grads.append(torch.cat([p.grad.flatten() for p in self.params]).clone())

torch.set_num_threads(1)
world = train.world_from_env()
args = train.parse_args(["--kind", "laser", "--config", "tiny-channels", "--laser-batchnorm", "off",
                         "--dropout", "0", "--train", f"{work}/c00", "--val", f"{work}/c07",
                         "--batch-size", "5", "--seed", "3", "--device", "cpu"])
device = train.setup_world(args, world)
assert world.distributed and world.size == 2 and dist.get_backend() == "gloo"
for k, v in train.resolve_run(args, None).items():
    setattr(args, k, v)
cfg = train.dataclasses.replace(train.CONFIGS["tiny-channels"](), laser_batchnorm=False, dropout=0.0)
data = td.PairSet(td.open_caches([f"{work}/c00"], True, False, cfg), True, False)
data.subsample_random(11, 3)                  # global batches of 5, 5, 1: slices 2|3, 2|3, 0|1
whole = [b["rotation_class"] for b in data.batches(5, True, 3, 1)]
mine = [b["rotation_class"] for b in data.batches(5, True, 3, 1, 0, world.rank, world.size)]
parts = [None] * world.size
dist.all_gather_object(parts, mine)
for j, w in enumerate(whole):                 # the ranks' slices, in rank order, are the batch
    assert np.array_equal(np.concatenate([p[j] for p in parts]), w), f"batch {j}: slices differ"
torch.manual_seed(3)
model = FusionV1(cfg, "laser")
ref = FusionV1(cfg, "laser")
ref.load_state_dict(model.state_dict())
ddp = torch.nn.parallel.DistributedDataParallel(model)
rec = Recorder(model.parameters())
out = train.train_epoch(ddp, rec, data, args, 1, device, world)
if world.main:
    one = Recorder(ref.parameters())
    solo = train.train_epoch(ref, one, data, args, 1, device)
    assert len(one.grads) == len(rec.grads) == 3, (len(one.grads), len(rec.grads))
    for j, (a, b) in enumerate(zip(one.grads, rec.grads)):
        err = (a - b).abs().max().item() / a.abs().max().item()
        print(f"batch {j} ({len(whole[j])} pairs): max gradient difference {err:.2e} of the largest component")
        assert err <= 1e-5, f"batch {j}: the DDP gradient differs from the 1-process one by {err:.3g}"
    for k in ("train_loss", "train_bce_t", "train_bce_r"):
        assert abs(out[k] - solo[k]) <= 1e-6 * abs(solo[k]), (k, out[k], solo[k])
    assert out["train_pairs"] == solo["train_pairs"] == 11 and out["lr_end"] == solo["lr_end"], (out, solo)
    print("gradients and losses: the 2-process step is the 1-process step of the global batch")
dist.destroy_process_group()
EOF
PYTHONPATH="$tools" "$py" -m torch.distributed.run "${launch[@]}" "$work/grad_check.py" "$work" "$tools" \
  > "$work/grad.out" 2>&1 || { cat "$work/grad.out"; echo "FAIL: the gradient check failed"; exit 1; }
grep "^batch\|^gradients" "$work/grad.out"
end=$(date +%s%N)
echo "OK: train DDP test in $(( (end - start) / 1000000 )) ms"
