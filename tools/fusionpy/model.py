"""fusion-v1 in PyTorch: CNN-Laser, CNN-Cam, the two ordinal heads, and the ordinal helpers.

The network of docs/spec.md §5 with every size taken from a `ModelConfig`, whose
fields mirror the header of the weight file (docs/weight-format.md). Three model kinds share the
heads: "fusion" (camera features first, then laser features), "laser" and "camera".

The forward pass takes RAW inputs, exactly what the C++ pre-processor produces:
    scans  [B, laser_channels, laser_length]   horizontal ranges in metres (0 = empty bin),
                                               [s_{t-1}, s_t]; multiplied by laser_scale inside
    images [B, camera_channels, H, W]          float 0..255, [RGB of c_{t-1}, RGB of c_t];
                                               (x/255 - mean) / std per RGB channel inside
and returns (rotation_logits [B, K_r - 1], translation_logits [B, K_t - 1]); a sigmoid on them
gives P(class > k). The ordinal helpers at the end implement docs/spec.md §6 (classes, targets, loss, decoding).

Module names map onto the weight file's tensor names: laser.conv1..6 / laser.fc are the tensors
themselves (with `laser_batchnorm`, laser.bnN folds into laser.convN at export; with
`laser_difference_gain`, the input reparametrisation folds into laser.conv1); camera.convN.conv +
camera.convN.bn fold into camera.convN.{weight,bias} at export.

Initialisation (`init_weights`, applied by FusionV1): Kaiming-normal (fan-in) for every convolution
and linear layer, with the slope of the activation that follows it (0 for ReLU, 0.1 for the camera's
LeakyReLU, linear for the heads' last layer), zero biases. PyTorch's default (uniform ±1/sqrt(fan-in),
gain 1/sqrt(3)) shrinks the laser features by ~3x a layer: at init the 256 laser features are
tiny and barely vary across inputs, and training sits on the label prior for tens of thousands of
pairs before it learns anything else.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Optional, Tuple

import torch
import torch.nn as nn
import torch.nn.functional as F

from . import ordinal, safe_checkpoint, test_configs

MODEL_KINDS = ("fusion", "laser", "camera")
# Header field model_kind (weight-format.md): 1 fusion, 2 laser, 3 camera.
MODEL_KIND_CODES = {"fusion": 1, "laser": 2, "camera": 3}
CAMERA_LAYER_NAMES = ("conv1", "conv2", "conv3", "conv3_1", "conv4", "conv4_1", "conv5", "conv5_1",
                      "conv6")
LASER_LAYER_NAMES = tuple(f"conv{i}" for i in range(1, 7))

# ImageNet RGB statistics (torchvision's), the usual choice for a FlowNet/DeepVO encoder.
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)

BATCHNORM_EPS = 1e-5
LEAKY_SLOPE = 0.1


@dataclass
class ModelConfig:
    """Every size of fusion-v1; field names are those of the weight-file header."""
    laser_channels: int = 2
    laser_length: int = 3601
    # (out_channels, kernel, stride, padding, pool) per Conv1d; pool 0 = none.
    laser_convs: Tuple[Tuple[int, int, int, int, int], ...] = (
        (32, 3, 1, 1, 0), (32, 3, 2, 1, 2), (64, 3, 1, 1, 0),
        (64, 3, 2, 1, 2), (128, 3, 1, 1, 0), (128, 3, 2, 1, 2))
    camera_channels: int = 6
    camera_height: int = 128
    camera_width: int = 416
    # (out_channels, kernel, stride, padding) per Conv2d, square kernels (DeepVO / FlowNetS).
    camera_convs: Tuple[Tuple[int, int, int, int], ...] = (
        (64, 7, 2, 3), (128, 5, 2, 2), (256, 5, 2, 2), (256, 3, 1, 1), (512, 3, 2, 1),
        (512, 3, 1, 1), (512, 3, 2, 1), (512, 3, 1, 1), (1024, 3, 2, 1))
    laser_features: int = 256
    camera_features: int = 256
    head_hidden: int = 128
    laser_scale: float = 1.0 / 80.0
    camera_mean: Tuple[float, float, float] = IMAGENET_MEAN
    camera_std: Tuple[float, float, float] = IMAGENET_STD
    rotation_classes: int = 112
    rotation_lo: float = math.radians(-5.6)      # rad
    rotation_width: float = math.radians(0.1)    # rad
    translation_classes: int = 270
    translation_lo: float = 0.0                  # m
    translation_width: float = 0.01              # m
    # Training only, not in the weight file: BatchNorm1d after each laser conv (before its ReLU),
    # folded into the conv's weight and bias at export, so the engine sees the same graph.
    laser_batchnorm: bool = False
    # Training only, folded into laser.conv1 at export: with G > 0 conv1 sees [s_{t-1}, G (s_t - s_{t-1})]
    # instead of [s_{t-1}, s_t]. The same function class (a linear map of conv1's input channels),
    # but the motion signal (range differences of cm, 1e-4 of the scaled input) gets its own weights
    # at a usable scale instead of being the small difference of two large terms to learn.
    laser_difference_gain: float = 0.0
    # Training only, not in the weight file: the dropout probability of the heads' two Dropout
    # layers (identity at inference; the paper's 0.5). Checkpoints without the field get 0.5.
    dropout: float = 0.5

    @classmethod
    def paper(cls) -> "ModelConfig":
        return cls()

    @classmethod
    def tiny(cls) -> "ModelConfig":
        """Same topology (6 laser convs with 3 pools, 9 camera convs, two heads), small sizes: laser
        2 x 301, camera 6 x 40 x 72, 32 features, 16 hidden. The sizes live in test_configs.json,
        which the C++ tests read too (tests/support/tiny_config.hpp)."""
        return cls(**test_configs.sizes("tiny"))

    @classmethod
    def from_dict(cls, d: dict) -> "ModelConfig":
        """Inverse of dataclasses.asdict (lists back to tuples); unknown keys are an error."""
        kw = dict(d)
        # Checkpoints of the fusion-v1 trunk written before fusion-v2's correlation trunk was taken
        # out hold its radius at 0; a trunk with K > 0 is read by the tools of commit 4244d47.
        radius = kw.pop("laser_correlation", 0)
        if radius != 0:
            raise ValueError(f"ModelConfig.laser_correlation: expected 0 (fusion-v1's trunk), found {radius} "
                             f"(fusion-v2's correlation trunk, docs/fusion-v2-proposal.md: git checkout 4244d47)")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kw) - names)
        if unknown:
            raise ValueError(f"ModelConfig: unknown field(s) {unknown}")
        for key in ("laser_convs", "camera_convs"):
            if key in kw:
                kw[key] = tuple(tuple(int(v) for v in row) for row in kw[key])
        for key in ("camera_mean", "camera_std"):
            if key in kw:
                kw[key] = tuple(float(v) for v in kw[key])
        return cls(**kw)

    # ---- derived sizes ------------------------------------------------------------------------
    def laser_lengths(self) -> list:
        """Length after each conv (and its pool): [L0, L1, ..., L6]."""
        lengths = [self.laser_length]
        n = self.laser_length
        for i, (out_c, k, s, p, pool) in enumerate(self.laser_convs):
            n = conv_out(n, k, s, p, f"laser.conv{i + 1}")
            if pool > 0:
                n = n // pool
                if n <= 0:
                    raise ValueError(f"laser.conv{i + 1}: AvgPool1d({pool}) leaves length {n}")
            lengths.append(n)
        return lengths

    def camera_sizes(self) -> list:
        """(H, W) after each conv: [(H0, W0), ..., (H9, W9)]."""
        h, w = self.camera_height, self.camera_width
        sizes = [(h, w)]
        for name, (out_c, k, s, p) in zip(CAMERA_LAYER_NAMES, self.camera_convs):
            h = conv_out(h, k, s, p, f"camera.{name} (height)")
            w = conv_out(w, k, s, p, f"camera.{name} (width)")
            sizes.append((h, w))
        return sizes

    def laser_flat(self) -> int:
        return self.laser_convs[-1][0] * self.laser_lengths()[-1]

    def camera_flat(self) -> int:
        h, w = self.camera_sizes()[-1]
        return self.camera_convs[-1][0] * h * w

    def head_inputs(self, kind: str) -> int:
        check_kind(kind)
        return {"fusion": self.camera_features + self.laser_features,
                "laser": self.laser_features, "camera": self.camera_features}[kind]

    def validate(self) -> None:
        if len(self.laser_convs) != 6:
            raise ValueError(f"ModelConfig.laser_convs: expected 6 convs, found {len(self.laser_convs)}")
        if len(self.camera_convs) != 9:
            raise ValueError(f"ModelConfig.camera_convs: expected 9 convs, found {len(self.camera_convs)}")
        for name in ("laser_channels", "laser_length", "camera_channels", "camera_height",
                     "camera_width", "laser_features", "camera_features", "head_hidden"):
            if getattr(self, name) <= 0:
                raise ValueError(f"ModelConfig.{name}: expected > 0, found {getattr(self, name)}")
        if self.laser_difference_gain < 0 or (self.laser_difference_gain > 0 and self.laser_channels != 2):
            raise ValueError(f"ModelConfig.laser_difference_gain: expected 0, or > 0 with 2 laser channels, "
                             f"found {self.laser_difference_gain} with {self.laser_channels} channels")
        if self.camera_channels % 3 != 0:
            raise ValueError(f"ModelConfig.camera_channels: expected a multiple of 3 (RGB images), "
                             f"found {self.camera_channels}")
        for name in ("rotation_classes", "translation_classes"):
            if getattr(self, name) < 2:
                raise ValueError(f"ModelConfig.{name}: expected >= 2, found {getattr(self, name)}")
        for name in ("rotation_width", "translation_width", "laser_scale"):
            if not getattr(self, name) > 0:
                raise ValueError(f"ModelConfig.{name}: expected > 0, found {getattr(self, name)}")
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"ModelConfig.dropout: expected 0 <= p < 1, found {self.dropout}")
        if any(not s > 0 for s in self.camera_std):
            raise ValueError(f"ModelConfig.camera_std: expected all > 0, found {self.camera_std}")
        for i, row in enumerate(self.laser_convs):
            if len(row) != 5 or min(row[:3]) <= 0 or row[3] < 0 or row[4] < 0:
                raise ValueError(f"ModelConfig.laser_convs[{i}]: expected (out>0, k>0, stride>0, "
                                 f"pad>=0, pool>=0), found {row}")
        for i, row in enumerate(self.camera_convs):
            if len(row) != 4 or min(row[:3]) <= 0 or row[3] < 0:
                raise ValueError(f"ModelConfig.camera_convs[{i}]: expected (out>0, k>0, stride>0, "
                                 f"pad>=0), found {row}")
        self.laser_lengths()
        self.camera_sizes()


def conv_out(n: int, k: int, s: int, p: int, what: str) -> int:
    """PyTorch's output size of a conv: floor((n + 2p - k) / s) + 1."""
    out = (n + 2 * p - k) // s + 1
    if out <= 0:
        raise ValueError(f"{what}: input {n}, kernel {k}, stride {s}, padding {p} gives output {out}")
    return out


def check_kind(kind: str) -> None:
    if kind not in MODEL_KINDS:
        raise ValueError(f"model kind: expected one of {MODEL_KINDS}, found {kind!r}")


# ---- the network ----------------------------------------------------------------------------------

class LaserCNN(nn.Module):
    """[B, C, L] ranges in m -> [B, laser_features]. Conv1d (+ BatchNorm1d) + ReLU (+ AvgPool1d) x6,
    Linear, ReLU."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        # Non-persistent: the constant lives in the config / weight-file header, not the state dict.
        self.register_buffer("scale", torch.tensor(cfg.laser_scale, dtype=torch.float32),
                             persistent=False)
        self.pools = []
        self.batchnorm = cfg.laser_batchnorm
        self.difference_gain = cfg.laser_difference_gain
        in_c = cfg.laser_channels
        for i, (name, (out_c, k, s, p, pool)) in enumerate(zip(LASER_LAYER_NAMES, cfg.laser_convs), 1):
            self.add_module(name, nn.Conv1d(in_c, out_c, k, stride=s, padding=p, bias=True))
            if self.batchnorm:
                self.add_module(f"bn{i}", nn.BatchNorm1d(out_c, eps=BATCHNORM_EPS))
            self.pools.append(pool)
            in_c = out_c
        self.fc = nn.Linear(cfg.laser_flat(), cfg.laser_features)

    def layer(self, i: int, x: torch.Tensor) -> torch.Tensor:
        """laser conv i (1-based), its BatchNorm, ReLU and pool: [B, in, L] -> [B, out, L']."""
        x = getattr(self, LASER_LAYER_NAMES[i - 1])(x)
        if self.batchnorm:
            x = getattr(self, f"bn{i}")(x)
        x = F.relu(x)
        pool = self.pools[i - 1]
        return F.avg_pool1d(x, pool, pool) if pool > 0 else x

    def forward(self, scans: torch.Tensor) -> torch.Tensor:
        x = scans * self.scale                          # [B, C, L]
        if self.difference_gain > 0:                    # [s_{t-1}, G (s_t - s_{t-1})], folded at export
            x = torch.stack((x[:, 0], self.difference_gain * (x[:, 1] - x[:, 0])), dim=1)
        for i in range(1, 7):
            x = self.layer(i, x)                        # [B, out, L']
        x = torch.flatten(x, 1)                         # [B, out*L6], channel-major (c*L + l)
        return F.relu(self.fc(x))                       # [B, laser_features]


class CameraBlock(nn.Module):
    """Conv2d (no bias) -> BatchNorm2d -> LeakyReLU(0.1); folded into conv + bias at export."""

    def __init__(self, in_c: int, out_c: int, k: int, s: int, p: int):
        super().__init__()
        self.conv = nn.Conv2d(in_c, out_c, k, stride=s, padding=p, bias=False)
        self.bn = nn.BatchNorm2d(out_c, eps=BATCHNORM_EPS)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.leaky_relu(self.bn(self.conv(x)), LEAKY_SLOPE)


class CameraCNN(nn.Module):
    """[B, 6, H, W] pixels 0..255 -> [B, camera_features]. DeepVO's 9 conv blocks, Linear, ReLU."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        groups = cfg.camera_channels // 3
        mean = torch.tensor(cfg.camera_mean, dtype=torch.float32).repeat(groups)   # [C]
        std = torch.tensor(cfg.camera_std, dtype=torch.float32).repeat(groups)     # [C]
        self.register_buffer("mean", mean.view(1, -1, 1, 1), persistent=False)
        self.register_buffer("std", std.view(1, -1, 1, 1), persistent=False)
        in_c = cfg.camera_channels
        for name, (out_c, k, s, p) in zip(CAMERA_LAYER_NAMES, cfg.camera_convs):
            self.add_module(name, CameraBlock(in_c, out_c, k, s, p))
            in_c = out_c
        self.fc = nn.Linear(cfg.camera_flat(), cfg.camera_features)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        x = (images / 255.0 - self.mean) / self.std     # [B, C, H, W]
        for name in CAMERA_LAYER_NAMES:
            x = getattr(self, name)(x)                  # [B, out, H', W']
        x = torch.flatten(x, 1)                         # [B, out*H9*W9], channel-major
        return F.relu(self.fc(x))                       # [B, camera_features]


class Head(nn.Module):
    """Dropout(p) -> Linear(in, hidden) -> ReLU -> Dropout(p) -> Linear(hidden, K - 1); p is
    ModelConfig.dropout (the paper's 0.5)."""

    def __init__(self, in_features: int, hidden: int, outputs: int, dropout: float = 0.5):
        super().__init__()
        self.drop1 = nn.Dropout(dropout)
        self.fc1 = nn.Linear(in_features, hidden)
        self.drop2 = nn.Dropout(dropout)
        self.fc2 = nn.Linear(hidden, outputs)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc2(self.drop2(F.relu(self.fc1(self.drop1(x)))))   # [B, K - 1] logits


class FusionV1(nn.Module):
    """fusion-v1 of kind "fusion", "laser" or "camera"; see the module docstring for I/O."""

    def __init__(self, cfg: ModelConfig, kind: str = "fusion"):
        super().__init__()
        check_kind(kind)
        cfg.validate()
        self.cfg = cfg
        self.kind = kind
        if kind in ("fusion", "camera"):
            self.camera = CameraCNN(cfg)
        if kind in ("fusion", "laser"):
            self.laser = LaserCNN(cfg)
        n_in = cfg.head_inputs(kind)
        self.head_rotation = Head(n_in, cfg.head_hidden, cfg.rotation_classes - 1, cfg.dropout)
        self.head_translation = Head(n_in, cfg.head_hidden, cfg.translation_classes - 1, cfg.dropout)
        init_weights(self)

    def features(self, scans: Optional[torch.Tensor], images: Optional[torch.Tensor]) -> torch.Tensor:
        parts = []
        if self.kind in ("fusion", "camera"):
            if images is None:
                raise ValueError(f"FusionV1({self.kind}): images are required")
            parts.append(self.camera(images))           # camera FIRST
        if self.kind in ("fusion", "laser"):
            if scans is None:
                raise ValueError(f"FusionV1({self.kind}): scans are required")
            parts.append(self.laser(scans))
        return parts[0] if len(parts) == 1 else torch.cat(parts, dim=1)   # [B, head_inputs]

    def forward(self, scans: Optional[torch.Tensor] = None, images: Optional[torch.Tensor] = None):
        f = self.features(scans, images)
        return self.head_rotation(f), self.head_translation(f)


def init_weights(model: "FusionV1") -> None:
    """Kaiming-normal (fan-in) weights for the activation that follows each layer, zero biases;
    BatchNorm at (1, 0). See the module docstring."""
    def kaiming(layer: nn.Module, slope) -> None:
        if slope is None:                               # no activation after it
            nn.init.kaiming_normal_(layer.weight, nonlinearity="linear")
        else:
            nn.init.kaiming_normal_(layer.weight, a=slope, nonlinearity="leaky_relu")
        if layer.bias is not None:
            nn.init.zeros_(layer.bias)

    for m in model.modules():
        if isinstance(m, LaserCNN):
            for name in LASER_LAYER_NAMES:
                kaiming(getattr(m, name), 0.0)
            kaiming(m.fc, 0.0)
        elif isinstance(m, CameraCNN):
            for name in CAMERA_LAYER_NAMES:
                kaiming(getattr(m, name).conv, LEAKY_SLOPE)
            kaiming(m.fc, 0.0)
        elif isinstance(m, Head):
            kaiming(m.fc1, 0.0)
            kaiming(m.fc2, None)
        elif isinstance(m, (nn.BatchNorm1d, nn.BatchNorm2d)):
            nn.init.ones_(m.weight)
            nn.init.zeros_(m.bias)


# ---- checkpoints ----------------------------------------------------------------------------------

def save_checkpoint(model: FusionV1, path: str) -> None:
    torch.save({"config": dataclasses.asdict(model.cfg), "kind": model.kind,
                "state_dict": model.state_dict()}, path)


def load_checkpoint(path: str) -> FusionV1:
    """A FusionV1 from a checkpoint, read with safe_checkpoint (no code in the file runs); ValueError
    (safe_checkpoint.CheckpointError) naming the file when it is not one."""
    return model_from_checkpoint(safe_checkpoint.load(path), path)


def model_from_checkpoint(ckpt: dict, path: str) -> FusionV1:
    """The FusionV1 of a checkpoint already read (safe_checkpoint.load); ValueError naming `path`."""
    for key in ("config", "kind", "state_dict"):
        if key not in ckpt:
            raise ValueError(f"{path}: checkpoint lacks the key {key!r} "
                             f"(expected config, kind, state_dict; found {sorted(ckpt)})")
    model = FusionV1(ModelConfig.from_dict(ckpt["config"]), ckpt["kind"])
    model.load_state_dict(ckpt["state_dict"], strict=True)
    return model


# ---- ordinal classes, targets, loss and decoding (docs/spec.md §6) ---------------------------------------

def bins(cfg: ModelConfig, head: str) -> Tuple[float, float, int]:
    """(lo, width, K) of head "rotation" (rad) or "translation" (m)."""
    if head == "rotation":
        return cfg.rotation_lo, cfg.rotation_width, cfg.rotation_classes
    if head == "translation":
        return cfg.translation_lo, cfg.translation_width, cfg.translation_classes
    raise ValueError(f"head: expected 'rotation' or 'translation', found {head!r}")


def classes_from_values(values: torch.Tensor, lo: float, width: float, k: int) -> torch.Tensor:
    """y = clamp(floor((v - lo) / width), 0, K - 1) (fusionpy.ordinal). [B] -> [B] int64 tensor."""
    if isinstance(values, torch.Tensor):
        values = values.detach().cpu().to(torch.float64).numpy()
    return torch.from_numpy(ordinal.classes_from_values(values, lo, width, k))


def ordinal_targets(classes: torch.Tensor, k: int) -> torch.Tensor:
    """target_j = 1 if y > j, j = 0 .. K-2. [B] int -> [B, K-1] float32."""
    j = torch.arange(k - 1, device=classes.device)
    return (classes.unsqueeze(-1) > j).to(torch.float32)


def ordinal_bce(logits: torch.Tensor, classes: torch.Tensor, count: Optional[int] = None) -> torch.Tensor:
    """BCE summed over the K-1 outputs, averaged over the batch. logits [B, K-1], classes [B].
    count: divide the sum by this instead of B (B pairs that are one shard of a batch of `count`;
    B may be 0)."""
    targets = ordinal_targets(classes, logits.shape[-1] + 1).to(logits.dtype)
    return F.binary_cross_entropy_with_logits(logits, targets, reduction="sum") / \
        (logits.shape[0] if count is None else count)


def fusion_loss(rotation_logits, translation_logits, rotation_classes, translation_classes,
                beta: float = 1.0) -> torch.Tensor:
    """Paper Eq. 4: L = BCE_t + beta * BCE_r."""
    return ordinal_bce(translation_logits, translation_classes) + \
        beta * ordinal_bce(rotation_logits, rotation_classes)


def decode_hard(logits: torch.Tensor, lo: float, width: float) -> torch.Tensor:
    """Paper decoding at the bin centre: rank = sum_k [logit_k > 0]; lo + (rank + 0.5) * width."""
    rank = (logits > 0).sum(dim=-1).to(torch.float64)
    return lo + (rank + 0.5) * width


def decode_soft(logits: torch.Tensor, lo: float, width: float) -> torch.Tensor:
    """Soft decoding: E[y] = sum_k sigmoid(logit_k); lo + (E[y] + 0.5) * width."""
    expected = torch.sigmoid(logits.to(torch.float64)).sum(dim=-1)
    return lo + (expected + 0.5) * width


def decode(cfg: ModelConfig, rotation_logits, translation_logits, soft: bool = False):
    """(delta_theta [B] rad, delta_d [B] m) from the two heads' logits."""
    fn = decode_soft if soft else decode_hard
    lo_r, w_r, _ = bins(cfg, "rotation")
    lo_t, w_t, _ = bins(cfg, "translation")
    return fn(rotation_logits, lo_r, w_r), fn(translation_logits, lo_t, w_t)
