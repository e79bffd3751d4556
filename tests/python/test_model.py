"""fusion-v1 in PyTorch (fusionpy.model): output and intermediate shapes for every kind, the sizes
the config computes, the config checks, and configs read back from checkpoints.
Run: /usr/bin/python3 -m pytest tests/python
"""
import dataclasses

import pytest
import torch

from fusionpy.model import MODEL_KINDS, FusionV1, ModelConfig
from fusionpy import test_configs


@pytest.mark.parametrize("kind", MODEL_KINDS)
@pytest.mark.parametrize("config", ["tiny", "paper"])
def test_output_shapes(kind, config):
    cfg = ModelConfig.tiny() if config == "tiny" else ModelConfig.paper()
    model = FusionV1(cfg, kind).eval()
    b = 2
    scans = torch.rand(b, cfg.laser_channels, cfg.laser_length) * 40 if kind != "camera" else None
    images = torch.rand(b, cfg.camera_channels, cfg.camera_height, cfg.camera_width) * 255 \
        if kind != "laser" else None
    with torch.no_grad():
        rot, trans = model(scans, images)
    assert rot.shape == (b, cfg.rotation_classes - 1)
    assert trans.shape == (b, cfg.translation_classes - 1)
    assert torch.isfinite(rot).all() and torch.isfinite(trans).all()


def test_the_branch_sizes_chain_as_the_config_says():
    cfg = ModelConfig.tiny()
    model = FusionV1(cfg, "fusion").eval()
    x = torch.rand(1, cfg.laser_channels, cfg.laser_length)
    lengths = [cfg.laser_length]
    with torch.no_grad():
        h = x * cfg.laser_scale
        for i in range(1, 7):                      # layer() is 1-based, as conv1..conv6
            h = model.laser.layer(i, h)
            lengths.append(h.shape[-1])
        assert h.shape[1] * h.shape[-1] == cfg.laser_flat()
        img = torch.rand(1, cfg.camera_channels, cfg.camera_height, cfg.camera_width)
        sizes = [(cfg.camera_height, cfg.camera_width)]
        for name in ("conv1", "conv2", "conv3", "conv3_1", "conv4", "conv4_1", "conv5", "conv5_1", "conv6"):
            img = getattr(model.camera, name)(img)
            sizes.append(tuple(img.shape[-2:]))
        assert img.shape[1] * img.shape[2] * img.shape[3] == cfg.camera_flat()
    assert lengths[-1] == cfg.laser_lengths()[-1]
    assert sizes == [tuple(s) for s in cfg.camera_sizes()]
    assert cfg.head_inputs("fusion") == cfg.laser_features + cfg.camera_features
    assert cfg.head_inputs("laser") == cfg.laser_features


def test_tiny_is_the_shared_test_configuration():
    """ModelConfig.tiny() is test_configs.json's "tiny", the file the C++ tests read."""
    sizes = test_configs.sizes("tiny")
    cfg = ModelConfig.tiny()
    for k, v in sizes.items():
        assert getattr(cfg, k) == v, k
    assert (cfg.laser_length, cfg.camera_height, cfg.camera_width) == (301, 40, 72)
    with pytest.raises(KeyError, match="expected one of"):
        test_configs.sizes("huge")


@pytest.mark.parametrize("change, field", [
    (dict(laser_length=0), "laser_length"),
    (dict(camera_channels=4), "camera_channels"),
    (dict(rotation_classes=1), "rotation_classes"),
    (dict(translation_width=0.0), "translation_width"),
    (dict(camera_std=(0.2, 0.0, 0.2)), "camera_std"),
    (dict(laser_convs=((8, 3, 1, 1, 0),) * 5), "laser_convs"),
    (dict(dropout=1.0), "dropout"),
])
def test_bad_configs_are_refused_naming_the_field(change, field):
    cfg = dataclasses.replace(ModelConfig.tiny(), **change)
    with pytest.raises(ValueError, match=field):
        FusionV1(cfg, "fusion")


def test_checkpoint_configs_round_trip_and_the_removed_correlation_field_is_read_at_zero_only():
    """from_dict inverts asdict; a config saved while ModelConfig still had fusion-v2's
    laser_correlation (0 in every fusion-v1 checkpoint) still loads, and a correlation trunk is
    refused naming the field and the commit that reads it."""
    cfg = dataclasses.replace(ModelConfig.tiny(), laser_batchnorm=True, laser_difference_gain=16.0)
    saved = dataclasses.asdict(cfg)
    assert ModelConfig.from_dict(saved) == cfg
    assert ModelConfig.from_dict(dict(saved, laser_correlation=0)) == cfg
    with pytest.raises(ValueError, match="laser_correlation.*4244d47"):
        ModelConfig.from_dict(dict(saved, laser_correlation=16))
    with pytest.raises(ValueError, match="unknown field"):
        ModelConfig.from_dict(dict(saved, laser_corelation=0))
