// fusion info WEIGHTS [--json] [--kernels] [--precision f32|bf16|int8]: what a weight file holds, which
// kernel path this machine uses, and the layer plan (element type, algorithm, kernel per layer).
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "fusion/kernels/cpu_features.hpp"
#include "kernels/kernel_registry.hpp"
#include "kernels/kernel_table.hpp"
#include "fusion/model/network.hpp"
#include "fusion/model/weight_file.hpp"

namespace fusion::cli {
namespace {

std::string conv_names(const ElementKernels& k) {
  std::string names;
  for (std::size_t i = 0; i < k.conv_count; ++i) names += (i ? ", " : "") + std::string(k.conv[i].name);
  return names;
}

struct InfoOptions {
  std::string weights;
  bool json = false;
  bool kernels = false;
  std::string precision = "f32";  // the plan's
};

long peak_rss_kib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

void run_info(const InfoOptions& o) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const WeightFile wf = WeightFile::load(o.weights);
  const auto t1 = clock::now();
  const ModelConfig& c = wf.config();
  const Isa isa = selected_isa();
  const KernelTable& kt = kernel_table(isa);
  const Precision precision = parse_precision(o.precision);
  const Network net(wf, NetworkOptions{1, true, isa});
  // The plan at --precision (the file's other figures are the fp32 network's).
  const Network planned(wf, NetworkOptions{1, true, isa, precision});
  const auto t2 = clock::now();
  const double load_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  const double pack_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  const double rss_mib = double(peak_rss_kib()) / 1024.0;
  const double rad_to_deg = 180.0 / 3.14159265358979323846;

  nlohmann::json j;
  char crc[16];
  std::snprintf(crc, sizeof crc, "0x%08x", wf.checksum());
  j["file"] = o.weights;
  j["format_version"] = wf.format_version();
  j["model_kind"] = std::string(model_kind_name(c.kind));
  j["file_size"] = wf.file_size();
  j["checksum"] = crc;
  j["dtype"] = wf.dtype_summary();
  j["tensor_count"] = wf.tensors().size();
  std::size_t parameters = 0;
  for (const TensorInfo& t : wf.tensors()) parameters += t.elements();
  j["parameters"] = parameters;
  if (c.has_laser()) {
    nlohmann::json convs = nlohmann::json::array();
    const auto sizes = laser_layer_sizes(c);
    for (std::size_t i = 0; i < kLaserConvCount; ++i) {
      const LaserConvSpec& s = c.laser_convs[i];
      convs.push_back({{"out_channels", s.out_channels}, {"kernel", s.kernel}, {"stride", s.stride},
                       {"padding", s.padding}, {"pool", s.pool}, {"output_length", sizes[i].width}});
    }
    j["laser"] = {{"channels", c.laser_channels}, {"length", c.laser_length}, {"convs", convs},
                  {"features", c.laser_features}, {"scale", c.laser_scale}};
  }
  if (c.has_camera()) {
    nlohmann::json convs = nlohmann::json::array();
    const auto sizes = camera_layer_sizes(c);
    for (std::size_t i = 0; i < kCameraConvCount; ++i) {
      const CameraConvSpec& s = c.camera_convs[i];
      convs.push_back({{"name", std::string(kCameraConvNames[i])}, {"out_channels", s.out_channels}, {"kernel", s.kernel},
                       {"stride", s.stride}, {"padding", s.padding},
                       {"output", {sizes[i].channels, sizes[i].height, sizes[i].width}}});
    }
    j["camera"] = {{"channels", c.camera_channels}, {"height", c.camera_height}, {"width", c.camera_width},
                   {"convs", convs}, {"features", c.camera_features}, {"mean", c.camera_mean}, {"std", c.camera_std}};
  }
  j["head_hidden"] = c.head_hidden;
  j["rotation"] = {{"classes", c.rotation.classes}, {"lo_deg", c.rotation.lo * rad_to_deg},
                   {"width_deg", c.rotation.width * rad_to_deg}};
  j["translation"] = {{"classes", c.translation.classes}, {"lo_m", c.translation.lo}, {"width_m", c.translation.width}};
  j["gflop_per_frame"] = double(net.flops_per_frame()) * 1e-9;
  j["startup"] = {{"load_ms", load_ms}, {"pack_ms", pack_ms}, {"peak_rss_mib", rss_mib}};
  const ElementKernels& f32 = kt.of(ElementType::f32);
  const ElementKernels& bf16 = kt.of(ElementType::bf16);
  const ElementKernels& int8 = kt.of(ElementType::int8);
  j["bf16_available"] = bf16.runs;
  j["int8_kernels"] = int8.runs ? int8.isa : "none";
  j["int8_calibrated"] = c.int8_calibrated();
  // The translation prior (weight format 3): its mean Δd, the mean of the training pairs' labels.
  double prior_mean_m = 0.0;
  if (c.translation_prior) {
    const std::vector<float>& log_prior = wf.values("head_translation.log_prior");
    for (std::size_t k = 0; k < log_prior.size(); ++k)
      prior_mean_m += std::exp(double(log_prior[k])) * (c.translation.lo + (double(k) + 0.5) * c.translation.width);
  }
  j["translation_prior"] = c.translation_prior;
  if (c.translation_prior) j["translation_prior_mean_m"] = prior_mean_m;
  std::string winograd_layers;  // fp32, --conv auto
  for (const LayerInfo& l : net.layers())
    if (l.algorithm == "winograd_f4x4") winograd_layers += (winograd_layers.empty() ? "" : ", ") + l.name;
  j["winograd_layers"] = winograd_layers;
  // The plan of this file at --precision and --conv auto: layer, element type, algorithm, kernel.
  nlohmann::json plan = nlohmann::json::array();
  for (const LayerInfo& l : planned.layers())
    plan.push_back({{"layer", l.name}, {"element", std::string(element_type_name(l.element))}, {"algorithm", l.algorithm},
                    {"kernel", l.kernel}, {"gflop", double(l.flops) * 1e-9}});
  j["plan"] = plan;
  j["plan_precision"] = o.precision;
  nlohmann::json registry = nlohmann::json::array();
  for (const KernelEntry& e : kernel_registry())
    registry.push_back({{"op", std::string(kernel_op_name(e.op))}, {"element", std::string(element_type_name(e.element))},
                        {"path", std::string(isa_name(e.path))}, {"isa", std::string(e.isa)}, {"mr", e.mr}, {"nr", e.nr},
                        {"name", e.name}, {"runnable", e.runnable}});
  j["kernels"] = registry;
  j["kernel_path"] = {{"isa", std::string(isa_name(isa))},
                      {"detected", std::string(isa_name(detect_isa()))},
                      {"conv", conv_names(f32)},
                      {"linear", f32.linear.name},
                      {"avg_pool", kt.avg_pool.name},
                      {"sigmoid", kt.sigmoid.name}};

  if (o.json) {
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("%s: fusion-v1 weight file, format %u, %s model\n", o.weights.c_str(), wf.format_version(),
              std::string(model_kind_name(c.kind)).c_str());
  std::printf("  size %llu bytes, checksum %s (CRC-32, verified), dtype %s, %zu tensors, %zu parameters\n",
              static_cast<unsigned long long>(wf.file_size()), crc, wf.dtype_summary().c_str(), wf.tensors().size(),
              parameters);
  if (c.has_laser()) {
    std::printf("  laser:  %u x %u, scale %g; convs (out/k/s/p/pool -> length):", c.laser_channels, c.laser_length,
                double(c.laser_scale));
    const auto sizes = laser_layer_sizes(c);
    for (std::size_t i = 0; i < kLaserConvCount; ++i) {
      const LaserConvSpec& s = c.laser_convs[i];
      std::printf(" %u/%u/%u/%u/%u->%zu", s.out_channels, s.kernel, s.stride, s.padding, s.pool, sizes[i].width);
    }
    std::printf("; features %u\n", c.laser_features);
  }
  if (c.has_camera()) {
    std::printf("  camera: %u x %u x %u (C x H x W), mean (%g, %g, %g), std (%g, %g, %g)\n", c.camera_channels,
                c.camera_height, c.camera_width, double(c.camera_mean[0]), double(c.camera_mean[1]),
                double(c.camera_mean[2]), double(c.camera_std[0]), double(c.camera_std[1]), double(c.camera_std[2]));
    const auto sizes = camera_layer_sizes(c);
    for (std::size_t i = 0; i < kCameraConvCount; ++i) {
      const CameraConvSpec& s = c.camera_convs[i];
      std::printf("    %-8s %4u out, k %u, stride %u, pad %u -> %zu x %zu x %zu\n", std::string(kCameraConvNames[i]).c_str(),
                  s.out_channels, s.kernel, s.stride, s.padding, sizes[i].channels, sizes[i].height, sizes[i].width);
    }
    std::printf("    features %u\n", c.camera_features);
  }
  std::printf("  heads: hidden %u; rotation %u classes from %.3f deg by %.3f deg; translation %u classes from %.3f m by %.3f m\n",
              c.head_hidden, c.rotation.classes, c.rotation.lo * rad_to_deg, c.rotation.width * rad_to_deg,
              c.translation.classes, c.translation.lo, c.translation.width);
  std::printf("  %.3f GFLOP per frame\n", double(net.flops_per_frame()) * 1e-9);
  std::printf("  start-up: load + checks %.1f ms, packing %.1f ms; peak RSS of this process %.1f MiB\n", load_ms, pack_ms,
              rss_mib);
  std::printf("  bf16 precision (AVX512_BF16): %s\n", bf16.runs ? "available" : "not on this CPU");
  std::printf("  int8 precision: %s kernels; this file %s\n", int8.runs ? int8.isa : "no",
              c.has_camera() ? (c.int8_calibrated() ? "is calibrated" : "is not calibrated (export_weights.py --calibrate)")
                             : "has no camera (int8 changes nothing)");
  if (bf16.amx || int8.amx)
    std::printf("  Intel AMX (--amx on, the default): bf16 layers with Cin %% 32 == 0 on %s, int8 layers with Cin %% 64 == 0 on %s\n",
                bf16.amx ? bf16.amx.name : "none (no AMX-BF16)", int8.amx ? int8.amx.name : "none (no AMX-INT8)");
  else
    std::printf("  Intel AMX: %s\n", amx_tiles_usable() ? "not on this kernel path" : "not on this CPU (or not granted by Linux)");
  if (c.translation_prior)
    std::printf("  decoding: flat-prior by default (the file holds the training pairs' translation prior, mean %.3f m)\n",
                prior_mean_m);
  else
    std::printf("  decoding: soft (no translation prior in the file: export_weights.py --translation-prior)\n");
  std::printf("  kernel path: %s (detected %s; FUSION_ISA lowers it): %s, %s\n", std::string(isa_name(isa)).c_str(),
              std::string(isa_name(detect_isa())).c_str(), conv_names(f32).c_str(), f32.linear.name);
  std::printf("  Winograd F(4x4, 3x3) in fp32 (--conv auto): %s (%s)\n", winograd_layers.empty() ? "none" : winograd_layers.c_str(),
              f32.winograd_input.name);
  std::printf("  plan (%s, --conv auto): layer, element type, algorithm, kernel\n", o.precision.c_str());
  for (const LayerInfo& l : planned.layers())
    std::printf("    %-22s %-4s %-18s %s\n", l.name.c_str(), std::string(element_type_name(l.element)).c_str(),
                l.algorithm.c_str(), l.kernel.c_str());
  if (!o.kernels) return;
  std::printf("  kernels of this build (the registry; * = runs on this CPU):\n");
  for (const KernelEntry& e : kernel_registry()) {
    const std::string tile = e.mr ? std::to_string(e.mr) + "x" + std::to_string(e.nr) : "";
    std::printf("    %c %-15s %-4s %-7s %-11s %-6s %s\n", e.runnable ? '*' : ' ', std::string(kernel_op_name(e.op)).c_str(),
                std::string(element_type_name(e.element)).c_str(), std::string(isa_name(e.path)).c_str(),
                std::string(e.isa).c_str(), tile.c_str(), e.name);
  }
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto opts = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Print a weight file's kind, sizes, dtype, checksum and the kernel path");
  cmd->add_option("weights", opts->weights, "weight file (.fwt)")->required();
  cmd->add_flag("--json", opts->json, "print JSON (with the layer plan and the kernel registry)");
  cmd->add_flag("--kernels", opts->kernels, "also list every kernel of this build (the registry) and whether this CPU runs it");
  cmd->add_option("--precision", opts->precision, "the plan's precision: f32, bf16 (AVX512_BF16 CPUs) or int8 (a calibrated file)")
      ->check(CLI::IsMember({"f32", "bf16", "int8"}));
  cmd->callback([opts] { run_info(*opts); });
}

}  // namespace fusion::cli
