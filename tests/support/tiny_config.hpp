// A tiny fusion-v1 configuration for C++-only tests: the same topology as the paper one with small
// sizes (laser 61 bins, image 24 x 40, 4-16 channels).
#pragma once

#include "fusion/network/model_config.hpp"

namespace fusion::test {

inline ModelConfig tiny_config(ModelKind kind) {
  ModelConfig c;
  c.kind = kind;
  if (c.has_laser()) {
    c.laser_channels = 2;
    c.laser_length = 61;
    c.laser_convs = {{{4, 3, 1, 1, 0}, {4, 3, 2, 1, 2}, {8, 3, 1, 1, 0}, {8, 3, 2, 1, 2}, {8, 3, 1, 1, 0}, {8, 3, 2, 1, 2}}};
    c.laser_features = 8;
    c.laser_scale = 1.0f / 80.0f;
  }
  if (c.has_camera()) {
    c.camera_channels = 6;
    c.camera_height = 24;
    c.camera_width = 40;
    c.camera_convs = {{{4, 7, 2, 3}, {8, 5, 2, 2}, {8, 5, 2, 2}, {8, 3, 1, 1}, {16, 3, 2, 1},
                       {16, 3, 1, 1}, {16, 3, 2, 1}, {16, 3, 1, 1}, {16, 3, 2, 1}}};
    c.camera_features = 8;
    c.camera_mean = {0.485f, 0.456f, 0.406f};
    c.camera_std = {0.229f, 0.224f, 0.225f};
  }
  c.head_hidden = 8;
  const double deg = 3.14159265358979323846 / 180.0;
  c.rotation = {112, -5.6 * deg, 0.1 * deg};
  c.translation = {270, 0.0, 0.01};
  return c;
}

}  // namespace fusion::test

namespace fusion::test {

// The paper's input sizes (3601 laser bins, 416 x 128 images, so raw scans and raw KITTI-size
// images go through the real pre-processing) with the tiny configuration's channels.
inline ModelConfig paper_inputs_tiny_config(ModelKind kind) {
  ModelConfig c = tiny_config(kind);
  if (c.has_laser()) c.laser_length = 3601;
  if (c.has_camera()) {
    c.camera_height = 128;
    c.camera_width = 416;
  }
  return c;
}

}  // namespace fusion::test
