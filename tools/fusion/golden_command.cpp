// fusion golden WEIGHTS GOLDEN [--tolerance T] [--json] [--threads N]: runs the golden cases of
// tools/export_weights.py --golden through the engine on every kernel path this machine can run
// and reports the parity error (max |engine - PyTorch| / max |PyTorch| per head). Exit status 1
// when any case exceeds the tolerance.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "commands.hpp"
#include "fusion/model/network.hpp"
#include "fusion/model/golden_file.hpp"
#include "fusion/model/weight_file.hpp"

namespace fusion::cli {
namespace {

struct GoldenOptions {
  std::string weights, golden;
  double tolerance = 1e-4;
  int threads = 2;
  std::string precision = "f32";
  std::string conv = "auto";
  bool json = false;
};

void run_golden(const GoldenOptions& o) {
  const WeightFile wf = WeightFile::load(o.weights);
  const GoldenFile golden = load_golden_file(o.golden);
  nlohmann::json j;
  j["weights"] = o.weights;
  j["golden"] = o.golden;
  j["tolerance"] = o.tolerance;
  j["paths"] = nlohmann::json::array();
  double worst = 0.0;
  const Precision precision = parse_precision(o.precision);
  j["precision"] = o.precision;
  const ConvSelection conv = parse_conv_selection(o.conv);
  j["conv"] = o.conv;
  const Isa top = selected_isa();  // FUSION_ISA lowers it (and a bogus value is an error), as everywhere
  for (Isa isa : runnable_isas()) {
    if (static_cast<int>(isa) > static_cast<int>(top)) continue;
    if (precision != Precision::f32 && isa != Isa::avx512) continue;  // bf16 and int8 run on the AVX-512 path only
    Network net(wf, NetworkOptions{o.threads, true, isa, precision, conv});
    const auto results = compare_golden(net, golden);
    double path_worst = 0.0;
    nlohmann::json cases = nlohmann::json::array();
    for (const auto& r : results) {
      cases.push_back({{"rotation", r.rotation_error}, {"translation", r.translation_error}});
      path_worst = std::max(path_worst, r.worst());
    }
    worst = std::max(worst, path_worst);
    j["paths"].push_back({{"isa", std::string(isa_name(isa))}, {"worst", path_worst}, {"cases", cases}});
    if (!o.json)
      std::printf("%-7s %zu cases, worst parity error %.3g (max |engine - golden| / max |golden|)\n",
                  std::string(isa_name(isa)).c_str(), results.size(), path_worst);
  }
  j["worst"] = worst;
  j["pass"] = worst <= o.tolerance;
  if (o.json) std::cout << j.dump(2) << "\n";
  else std::printf("%s: worst %.3g, tolerance %.3g\n", worst <= o.tolerance ? "PASS" : "FAIL", worst, o.tolerance);
  if (worst > o.tolerance) throw std::runtime_error("parity error " + std::to_string(worst) + " exceeds " + std::to_string(o.tolerance));
}

}  // namespace

void add_golden_command(CLI::App& app) {
  auto opts = std::make_shared<GoldenOptions>();
  CLI::App* cmd = app.add_subcommand("golden", "Compare the engine with PyTorch's golden logits on every kernel path");
  cmd->add_option("weights", opts->weights, "weight file (.fwt)")->required();
  cmd->add_option("golden", opts->golden, "golden file from export_weights.py --golden")->required();
  cmd->add_option("--tolerance", opts->tolerance, "largest accepted parity error")->capture_default_str();
  cmd->add_option("--threads", opts->threads, "engine threads")->capture_default_str()->check(CLI::Range(1, 256));
  cmd->add_option("--precision", opts->precision, "f32, bf16 (AVX512_BF16 CPUs) or int8 (AVX512-VNNI, a calibrated file)")
      ->check(CLI::IsMember({"f32", "bf16", "int8"}))->capture_default_str();
  cmd->add_option("--conv", opts->conv, "fp32 3x3 stride-1 layers: auto (Winograd where it pays), direct, winograd")
      ->check(CLI::IsMember({"auto", "direct", "winograd"}))->capture_default_str();
  cmd->add_flag("--json", opts->json, "print JSON");
  cmd->callback([opts] { run_golden(*opts); });
}

}  // namespace fusion::cli
