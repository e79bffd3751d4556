#!/usr/bin/env bash
# Smoke test of tools/train.py without the C++ tools: writes two tiny `fusion prep` caches with numpy
# (tests/train_caches.py: random scans and images, poses integrated from random planar motions,
# pairs.bin classes from the paper bins, meta.json with the keys prep writes; docs/data.md §5),
# trains each kind for one epoch on 16 pairs with --config tiny-channels, resumes the laser run for a
# second epoch and checks that it equals an uninterrupted 2-epoch run bit for bit, initialises a
# fusion model from the laser and camera checkpoints (--freeze-branches, so the branches must come
# out unchanged), exports it with tools/export_weights.py, and checks two malformed caches are
# refused with a clear message.
# Usage: tests/train_smoke.sh [TMPDIR]   Exit 77 (skip) when /usr/bin/python3 has no torch.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/torch_test_env.sh"
skip_unless_python "import torch" "import torch (apt-get install python3-torch)"
make_work train_smoke "${1:-}"
export OMP_NUM_THREADS=2
start=$(date +%s%N)

"$py" "$here/train_caches.py" "$work"        # c00: 16 training pairs, c07: 8 validation pairs

train() { "$py" "$tools/train.py" --config tiny-channels --train "$work/c00" --val "$work/c07" \
            --batch-size 8 --threads 2 --device cpu --seed 5 "$@"; }

for kind in camera fusion; do
  echo "== $kind, 1 epoch"
  train --kind "$kind" --epochs 1 --out "$work/$kind" 2>/dev/null
done
echo "== laser, a 2-epoch run interrupted after epoch 1 and resumed; and 2 epochs in one go"
train --kind laser --epochs 2 --stop-after-epoch 1 --out "$work/laser" 2>/dev/null
train --epochs 2 --out "$work/laser" --resume 2>/dev/null
train --kind laser --epochs 2 --out "$work/laser2" 2>/dev/null
echo "== fusion from the laser and camera checkpoints, branches frozen"
train --kind fusion --epochs 1 --out "$work/fusion_init" --init-from "$work/laser/last.pt" \
      "$work/camera/last.pt" --freeze-branches 2>/dev/null
echo "== fusion with the laser model's heads (--heads-from laser): the initial model is the laser model"
train --kind fusion --epochs 1 --out "$work/fusion_heads" --init-from "$work/laser/last.pt" \
      "$work/camera/last.pt" --heads-from laser --freeze-branches 2>/dev/null
echo "== camera warm-started from the 1-epoch camera run (--warm-start): its weights are epoch 0"
train --kind camera --epochs 1 --out "$work/camera_warm" --warm-start "$work/camera/last.pt" 2>/dev/null
echo "== laser warm-started with its branch frozen (--warm-start --freeze-branches): only the heads train"
train --kind laser --epochs 1 --out "$work/laser_heads" --warm-start "$work/laser/last.pt" --freeze-branches 2>/dev/null
if train --kind laser --epochs 1 --out "$work/freeze_bad" --freeze-branches 2>"$work/freeze_bad.err"; then
  echo "FAIL: --freeze-branches without a starting model was accepted"; exit 1
fi
grep -q "freeze-branches: expected together with --init-from or --warm-start" "$work/freeze_bad.err" || { cat "$work/freeze_bad.err"; exit 1; }
if train --kind laser --epochs 1 --out "$work/warm_bad" --warm-start "$work/camera/last.pt" 2>"$work/warm_bad.err"; then
  echo "FAIL: --warm-start with a camera checkpoint for --kind laser was accepted"; exit 1
fi
grep -q "field kind: expected 'laser'" "$work/warm_bad.err" || { cat "$work/warm_bad.err"; exit 1; }
echo "== --augment --mirror off is a run option: kept in the checkpoint, a resume that changes it is refused"
train --kind laser --epochs 2 --stop-after-epoch 1 --augment --mirror off --out "$work/no_mirror" 2>/dev/null
if train --epochs 2 --out "$work/no_mirror" --resume --mirror on 2>"$work/no_mirror.err"; then
  echo "FAIL: a resume with --mirror on of a --mirror off run was accepted"; exit 1
fi
grep -q "option --mirror: expected the checkpoint's False" "$work/no_mirror.err" || { cat "$work/no_mirror.err"; exit 1; }
grep -q '"bias_r_straight_deg"' "$work/no_mirror/train_log.jsonl" || { echo "FAIL: no bias in the log"; exit 1; }
PYTHONPATH="$tools" "$py" - "$work" "$tools" <<'EOF3'
import sys
import numpy as np, torch
work, tools = sys.argv[1], sys.argv[2]
from fusionpy.model import FusionV1, ModelConfig, load_checkpoint
import train
laser = load_checkpoint(f"{work}/laser/last.pt").eval()
from fusionpy import safe_checkpoint
ckpt = safe_checkpoint.load(f"{work}/fusion_heads/best.pt")
fusion = FusionV1(ModelConfig.from_dict(ckpt["config"]), "fusion")
train.init_from(fusion, [f"{work}/laser/last.pt", f"{work}/camera/last.pt"], "laser")
fusion.eval()
g = torch.Generator().manual_seed(3)
scans = torch.rand((3, 2, laser.cfg.laser_length), generator=g) * 40
images = torch.randint(0, 256, (3, 6, fusion.cfg.camera_height, fusion.cfg.camera_width), generator=g).float()
with torch.no_grad():
    (lr, lt), (fr, ft) = laser(scans, None), fusion(scans, images)
assert torch.allclose(lr, fr, atol=1e-5) and torch.allclose(lt, ft, atol=1e-5), (lr - fr).abs().max()
assert ckpt["epoch"] in (0, 1), ckpt["epoch"]     # best.pt: the initial model is a candidate (epoch 0)
print("heads from the laser model: the fusion model starts with the laser model's logits")
warm = safe_checkpoint.load(f"{work}/camera_warm/last.pt")
start = safe_checkpoint.load(f"{work}/camera/last.pt")
best = safe_checkpoint.load(f"{work}/camera_warm/best.pt")
if best["epoch"] == 0:   # the warm start itself won on validation: best.pt holds its weights
    for k, v in start["state_dict"].items():
        assert torch.equal(best["state_dict"][k], v), k
assert warm["epoch"] == 1 and any(not torch.equal(warm["state_dict"][k], v)
                                  for k, v in start["state_dict"].items())
print(f"warm start: epoch 0 is the starting weights (best.pt epoch {best['epoch']}), then it trains")
heads = safe_checkpoint.load(f"{work}/laser_heads/last.pt")["state_dict"]
start = safe_checkpoint.load(f"{work}/laser/last.pt")["state_dict"]
frozen = [k for k in start if k.startswith("laser.")]
assert frozen and all(torch.equal(heads[k], start[k]) for k in frozen), "the frozen laser branch moved"
assert any(not torch.equal(heads[k], start[k]) for k in start if k.startswith("head_")), "the heads did not train"
print(f"laser heads only: {len(frozen)} branch tensors unchanged, the heads trained")
EOF3
# (strides against the integrated poses and mirroring: tests/python/test_training_data.py)
train --kind laser --epochs 1 --out "$work/laser_aug" --augment --strides 1 2 2>/dev/null
echo "== export"
"$py" "$tools/export_weights.py" "$work/fusion_init/best.pt" "$work/fusion_init.fwt" \
      --golden "$work/fusion_init_golden.bin" --golden-cases 1

PYTHONPATH="$tools" "$py" - "$work" "$tools" <<'EOF'
import json, os, sys
import torch
work = sys.argv[1]
from fusionpy import safe_checkpoint
def sd(p): return safe_checkpoint.load(p)["state_dict"]
a, b = sd(f"{work}/laser/last.pt"), sd(f"{work}/laser2/last.pt")
bad = [k for k in a if not torch.equal(a[k], b[k])]
assert not bad, f"resumed run differs from the uninterrupted one in {bad}"
la, lb = [json.loads(l) for l in open(f"{work}/laser/train_log.jsonl")], \
         [json.loads(l) for l in open(f"{work}/laser2/train_log.jsonl")]
assert [r["epoch"] for r in la] == [1, 2], la
for ra, rb in zip(la, lb):
    for k in ("train_loss", "val_loss", "sigma_r_soft_deg", "sigma_r_hard_deg", "sigma_t_soft_m", "sigma_t_hard_m"):
        assert ra[k] == rb[k], (k, ra[k], rb[k])
f = sd(f"{work}/fusion_init/last.pt")
for branch, kind in (("laser", "laser"), ("camera", "camera")):
    src = sd(f"{work}/{kind}/last.pt")
    keys = [k for k in src if k.startswith(branch + ".")]
    assert keys
    bad = [k for k in keys if not torch.equal(src[k], f[k])]
    assert not bad, f"fusion {branch} branch differs from its checkpoint in {bad}"
for kind in ("laser", "camera", "fusion", "fusion_init"):
    assert os.path.isfile(f"{work}/{kind}/best.pt"), kind
print("resume exact, branches initialised, logs complete")
EOF

echo "== malformed caches are refused"
cp -r "$work/c07" "$work/nometa" && rm "$work/nometa/meta.json"
cp -r "$work/c07" "$work/short" && head -c 100000 "$work/c07/scans.f32" > "$work/short/scans.f32"
for bad in nometa:meta.json short:scans.f32; do
  dir=${bad%%:*} word=${bad#*:}
  if msg=$(train --kind laser --out "$work/bad_$dir" --val "$work/$dir" 2>&1); then
    echo "FAIL: a cache '$dir' was accepted"; exit 1
  fi
  echo "$msg" | grep -q "$word" || { echo "FAIL: the error does not name $word: $msg"; exit 1; }
  echo "refused: $msg"
done
echo "== caches of two laser scans (the layer and the terrain-free layer) are refused together"
cp -r "$work/c07" "$work/tf07"
PYTHONPATH="$tools" "$py" - "$work/tf07/meta.json" <<'EOF4'
import json, sys
meta = json.load(open(sys.argv[1]))
meta["laser"]["scan"] = "terrain_free"
json.dump(meta, open(sys.argv[1], "w"))
EOF4
if msg=$(train --kind laser --epochs 1 --out "$work/bad_mixed" --val "$work/tf07" 2>&1); then
  echo "FAIL: caches of the layer and of the terrain-free layer were accepted together"; exit 1
fi
echo "$msg" | grep -q "expected caches of one laser scan (meta.json laser.scan), found layer" || { echo "FAIL: $msg"; exit 1; }
echo "refused: $(echo "$msg" | tail -n 1)"
end=$(date +%s%N)
echo "OK: train smoke test in $(( (end - start) / 1000000 )) ms"
