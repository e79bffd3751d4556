"""PyTorch's per-frame latency on a fusion-v1 checkpoint: the peer fusion_bench is compared with.

    /usr/bin/python3 bench/torch_baseline.py CHECKPOINT.pt [--threads 2] [--frames 200] [--json]

Debian's torch 1.13 (oneDNN inside), batch 1, eval mode, no_grad, the same inputs shapes as the
engine (2 scans of laser_length ranges, 2 RGB images). Three variants, each timed frame by frame
after a warm-up: "eager" (the model as trained, BatchNorm separate), "folded" (BatchNorm folded into
the convolutions, the graph the engine runs) and "frozen" (folded + torch.jit.freeze +
optimize_for_inference). Prints p50/p99 ms per variant; --json prints one JSON object.
"""

import argparse
import json
import sys
import time

import torch

try:
    from fusionpy.model import load_checkpoint
except ImportError:
    sys.exit("torch_baseline: cannot import fusionpy (expected PYTHONPATH=tools, as bench/compare_peers.sh sets)")


def fold_batchnorm(model):
    from torch.nn.utils.fusion import fuse_conv_bn_eval
    if hasattr(model, "camera"):
        for name, block in model.camera.named_children():
            if hasattr(block, "conv") and hasattr(block, "bn"):
                block.conv = fuse_conv_bn_eval(block.conv, block.bn)
                block.bn = torch.nn.Identity()
    return model


def time_frames(fn, frames, warmup=10):
    for _ in range(warmup):
        fn()
    ms = []
    for _ in range(frames):
        t0 = time.perf_counter()
        fn()
        ms.append((time.perf_counter() - t0) * 1e3)
    ms.sort()
    return {"p50_ms": ms[len(ms) // 2], "p99_ms": ms[min(len(ms) - 1, len(ms) * 99 // 100)], "max_ms": ms[-1],
            "mean_ms": sum(ms) / len(ms), "frames": frames}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    model = load_checkpoint(a.checkpoint).eval()
    cfg = model.cfg
    scans = torch.rand(1, cfg.laser_channels, cfg.laser_length) * 80 if hasattr(model, "laser") else None
    images = (torch.rand(1, cfg.camera_channels, cfg.camera_height, cfg.camera_width) * 255).round() \
        if hasattr(model, "camera") else None
    results = {"torch": torch.__version__, "threads": a.threads, "kind": model.kind}
    with torch.no_grad():
        results["eager"] = time_frames(lambda: model(scans, images), a.frames)
        folded = fold_batchnorm(model)
        results["folded"] = time_frames(lambda: folded(scans, images), a.frames)
        try:
            traced = torch.jit.trace(folded, (scans, images)) if scans is not None and images is not None else \
                torch.jit.trace(folded, (scans,) if scans is not None else (None, images))
            frozen = torch.jit.optimize_for_inference(torch.jit.freeze(traced.eval()))
            results["frozen"] = time_frames(lambda: frozen(scans, images) if scans is not None and images is not None
                                            else frozen(scans) if scans is not None else frozen(None, images), a.frames)
        except Exception as e:  # report, do not hide: the other variants still stand
            results["frozen_error"] = str(e).splitlines()[0]
    best = min((v["p50_ms"], k) for k, v in results.items() if isinstance(v, dict))
    results["best"] = {"variant": best[1], "p50_ms": best[0]}
    if a.json:
        print(json.dumps(results, indent=2))
    else:
        for k, v in results.items():
            if isinstance(v, dict) and "p99_ms" in v:
                print(f"torch {results['torch']} {k:7s} {a.threads} threads: p50 {v['p50_ms']:.2f} ms, p99 {v['p99_ms']:.2f} ms")
        print(f"best: {best[1]} {best[0]:.2f} ms")


if __name__ == "__main__":
    main()
