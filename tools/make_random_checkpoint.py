"""Write a randomly initialised fusion-v1 checkpoint, for export and parity tests.

    /usr/bin/python3 tools/make_random_checkpoint.py --kind fusion|laser|camera \
        --config tiny|paper --seed S [--laser-recipe] OUT.pt

Weights are He-normal (fan-in, ReLU gain), biases uniform in [-0.1, 0.1]; then, layer by layer in
forward order, each conv / Linear is rescaled (weight and bias together) so that its output has
std 1 on a fixed random calibration batch (std 2 for the heads' fc2), in the manner of LSUV init: the
logits then depend on the inputs at an O(1) scale, neither vanishing nor saturated, which gives the
parity tests something to see. Every camera BatchNorm gets NON-TRIVIAL statistics (running_mean
~ N(0, 0.2^2), running_var uniform in [0.5, 2], weight uniform in [0.5, 1.5], bias uniform in
[-0.2, 0.2]) so that folding at export is exercised. --laser-recipe builds the laser branch as
tools/train.py trains it (BatchNorm1d after each conv, with such statistics too, and the difference
input reparametrisation, gain 16), so that both foldings into the laser convs are exercised.
Deterministic for a given seed.
The output is the checkpoint format of tools/fusionpy/model.py: {"config", "kind", "state_dict"}.
"""

import argparse
import dataclasses
import math

import torch

from fusionpy.model import CAMERA_LAYER_NAMES, LASER_LAYER_NAMES, MODEL_KINDS, FusionV1, ModelConfig, save_checkpoint


def randomize(model: FusionV1, seed: int) -> None:
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for module in model.modules():
            if isinstance(module, (torch.nn.Conv1d, torch.nn.Conv2d, torch.nn.Linear)):
                w = module.weight
                fan_in = w[0].numel()                                      # in * k (* k)
                w.copy_(torch.randn(w.shape, generator=g) * math.sqrt(2.0 / fan_in))
                if module.bias is not None:
                    module.bias.copy_(torch.rand(module.bias.shape, generator=g) * 0.2 - 0.1)
            elif isinstance(module, (torch.nn.BatchNorm1d, torch.nn.BatchNorm2d)):
                n = module.num_features
                module.running_mean.copy_(torch.randn(n, generator=g) * 0.2)
                module.running_var.copy_(torch.rand(n, generator=g) * 1.5 + 0.5)   # [0.5, 2]
                module.weight.copy_(torch.rand(n, generator=g) + 0.5)              # [0.5, 1.5]
                module.bias.copy_(torch.rand(n, generator=g) * 0.4 - 0.2)          # [-0.2, 0.2]
                module.num_batches_tracked.fill_(1)


def calibration_inputs(cfg: ModelConfig, kind: str, n: int, g: torch.Generator):
    """scans [n, C, L] in [0, 80) m with ~10 % zeros; images [n, C, H, W] integer-valued 0..255."""
    scans = images = None
    if kind in ("fusion", "laser"):
        scans = torch.rand((n, cfg.laser_channels, cfg.laser_length), generator=g) * 80.0
        scans[torch.rand(scans.shape, generator=g) < 0.1] = 0.0
    if kind in ("fusion", "camera"):
        images = torch.randint(0, 256, (n, cfg.camera_channels, cfg.camera_height,
                                        cfg.camera_width), generator=g).to(torch.float32)
    return scans, images


def calibrate(model: FusionV1, seed: int, cases: int = 8) -> None:
    """Rescale each conv / Linear so its output std is 1 (heads' fc2: 2) on a calibration batch."""
    layers = []                                           # forward order
    if model.kind in ("fusion", "camera"):
        layers += [(getattr(model.camera, n).conv, 1.0) for n in CAMERA_LAYER_NAMES]
        layers.append((model.camera.fc, 1.0))
    if model.kind in ("fusion", "laser"):
        layers += [(getattr(model.laser, n), 1.0) for n in LASER_LAYER_NAMES]
        layers.append((model.laser.fc, 1.0))
    for head in (model.head_rotation, model.head_translation):
        layers += [(head.fc1, 1.0), (head.fc2, 2.0)]
    scans, images = calibration_inputs(model.cfg, model.kind, cases,
                                       torch.Generator().manual_seed(seed + 1))
    model.eval()
    with torch.no_grad():
        for module, target in layers:
            seen = {}
            handle = module.register_forward_hook(lambda m, i, o: seen.__setitem__("out", o))
            model(scans, images)
            handle.remove()
            std = float(seen["out"].std())
            if not std > 0:
                raise RuntimeError(f"calibrate: a layer's output is constant (std {std})")
            module.weight.mul_(target / std)
            if module.bias is not None:
                module.bias.mul_(target / std)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kind", choices=MODEL_KINDS, required=True)
    ap.add_argument("--config", choices=("tiny", "paper"), required=True)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--laser-recipe", action="store_true",
                    help="laser branch with BatchNorm and the difference input (tools/train.py's defaults)")
    ap.add_argument("out", help="output checkpoint (.pt)")
    args = ap.parse_args()
    torch.set_num_threads(1)

    cfg = ModelConfig.tiny() if args.config == "tiny" else ModelConfig.paper()
    if args.laser_recipe:
        cfg = dataclasses.replace(cfg, laser_batchnorm=True, laser_difference_gain=16.0)
    torch.manual_seed(args.seed)
    model = FusionV1(cfg, args.kind)
    randomize(model, args.seed)
    calibrate(model, args.seed)
    save_checkpoint(model, args.out)
    n = sum(p.numel() for p in model.parameters())
    print(f"{args.out}: fusion-v1 {args.kind} ({args.config}), seed {args.seed}, {n} parameters")


if __name__ == "__main__":
    main()
