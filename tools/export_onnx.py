#!/usr/bin/env python3
"""A checkpoint as an ONNX model of the graph the engine runs: the peer a user would pick instead.

    /usr/bin/python3 tools/export_onnx.py CHECKPOINT.pt OUT.onnx

The network is the one `tools/export_weights.py` writes, not the training module: every BatchNorm
and the laser difference input are folded into the convolutions (export_weights.engine_tensors,
the same arithmetic), dropout is gone, so ONNX Runtime gets what the engine gets. Inputs are the
engine's raw inputs, batch 1, float32:
    scans  [1, laser_channels, laser_length]  ranges in m ([s_{t-1}, s_t]; x laser_scale inside)
    images [1, camera_channels, H, W]         0..255 ([RGB of c_{t-1}, RGB of c_t]; normalised inside)
(only those the model kind has); outputs rotation_logits [1, K_r - 1], translation_logits [1, K_t - 1].
The script checks the folded module against the checkpoint's own forward pass before exporting
(max |difference| / max |logit| <= 1e-4) and says so.
"""

from __future__ import annotations

import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

from export_weights import engine_tensors
from fusionpy.model import CAMERA_LAYER_NAMES, LASER_LAYER_NAMES, LEAKY_SLOPE, FusionV1, load_checkpoint


class FoldedNetwork(nn.Module):
    """fusion-v1 with BatchNorm and the difference input folded: convs with bias, the engine's graph."""

    def __init__(self, model: FusionV1, where: str):
        super().__init__()
        cfg, self.kind = model.cfg, model.kind
        folded = {k: torch.tensor(v, dtype=torch.float32) for k, v in engine_tensors(model, where)}
        sd = model.state_dict()
        self.laser_layers, self.camera_layers = [], []
        if self.kind in ("fusion", "laser"):
            self.laser_scale = cfg.laser_scale
            for name, (_, _, stride, pad, pool) in zip(LASER_LAYER_NAMES, cfg.laser_convs):
                self.register_buffer(f"laser_{name}_w", folded[f"laser.{name}.weight"])
                self.register_buffer(f"laser_{name}_b", folded[f"laser.{name}.bias"])
                self.laser_layers.append((name, stride, pad, pool))
            self.register_buffer("laser_fc_w", sd["laser.fc.weight"].float())   # PyTorch's (c*L + l) order
            self.register_buffer("laser_fc_b", sd["laser.fc.bias"].float())
        if self.kind in ("fusion", "camera"):
            self.register_buffer("camera_mean", model.camera.mean.clone())
            self.register_buffer("camera_std", model.camera.std.clone())
            for name, (_, _, stride, pad) in zip(CAMERA_LAYER_NAMES, cfg.camera_convs):
                self.register_buffer(f"camera_{name}_w", folded[f"camera.{name}.weight"])
                self.register_buffer(f"camera_{name}_b", folded[f"camera.{name}.bias"])
                self.camera_layers.append((name, stride, pad))
            self.register_buffer("camera_fc_w", sd["camera.fc.weight"].float())
            self.register_buffer("camera_fc_b", sd["camera.fc.bias"].float())
        self.head_rotation, self.head_translation = model.head_rotation, model.head_translation

    def forward(self, *inputs):
        parts = []
        if self.kind in ("fusion", "camera"):
            x = (inputs[-1] / 255.0 - self.camera_mean) / self.camera_std          # [1, 6, H, W]
            for name, stride, pad in self.camera_layers:
                x = F.leaky_relu(F.conv2d(x, getattr(self, f"camera_{name}_w"), getattr(self, f"camera_{name}_b"),
                                          stride=stride, padding=pad), LEAKY_SLOPE)
            parts.append(F.relu(F.linear(torch.flatten(x, 1), self.camera_fc_w, self.camera_fc_b)))
        if self.kind in ("fusion", "laser"):
            x = inputs[0] * self.laser_scale                                       # [1, 2, L]
            for name, stride, pad, pool in self.laser_layers:
                x = F.relu(F.conv1d(x, getattr(self, f"laser_{name}_w"), getattr(self, f"laser_{name}_b"),
                                    stride=stride, padding=pad))
                if pool > 0:
                    x = F.avg_pool1d(x, pool, pool)
            parts.append(F.relu(F.linear(torch.flatten(x, 1), self.laser_fc_w, self.laser_fc_b)))
        f = parts[0] if len(parts) == 1 else torch.cat(parts, dim=1)              # camera first
        return self.head_rotation(f), self.head_translation(f)


def example_inputs(model: FusionV1, seed: int = 0) -> tuple:
    cfg, g = model.cfg, torch.Generator().manual_seed(seed)
    out = []
    if model.kind in ("fusion", "laser"):
        out.append(torch.rand(1, cfg.laser_channels, cfg.laser_length, generator=g) * 80.0)
    if model.kind in ("fusion", "camera"):
        out.append(torch.rand(1, cfg.camera_channels, cfg.camera_height, cfg.camera_width, generator=g) * 255.0)
    return tuple(out)


def main() -> None:
    if len(sys.argv) != 3:
        sys.exit("usage: tools/export_onnx.py CHECKPOINT.pt OUT.onnx")
    ckpt, out = sys.argv[1], sys.argv[2]
    torch.set_num_threads(1)
    try:
        model = load_checkpoint(ckpt).eval()
    except ValueError as e:
        sys.exit(f"export_onnx: {e}")
    folded = FoldedNetwork(model, ckpt).eval()
    inputs = example_inputs(model)
    names = (["scans"] if model.kind in ("fusion", "laser") else []) + \
            (["images"] if model.kind in ("fusion", "camera") else [])
    with torch.no_grad():
        want = model(*inputs) if model.kind != "camera" else model(None, inputs[0])
        got = folded(*inputs)
    scale = max(float(w.abs().max()) for w in want)
    err = max(float((a - b).abs().max()) for a, b in zip(got, want)) / scale
    if not err <= 1e-4:
        sys.exit(f"export_onnx: {ckpt}: the folded network differs from the checkpoint's by {err:.3g} of "
                 f"the largest logit (expected <= 1e-4)")
    torch.onnx.export(folded, inputs, out, input_names=names,
                      output_names=["rotation_logits", "translation_logits"], opset_version=13,
                      do_constant_folding=True)
    print(f"export_onnx: {out}: {model.kind} model, inputs {', '.join(names)}; folded network = "
          f"checkpoint within {err:.2g} of the largest logit")


if __name__ == "__main__":
    main()
