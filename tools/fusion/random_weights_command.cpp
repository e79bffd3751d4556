// fusion random-weights OUT [--kind fusion|laser|camera] [--seed S] [--dtype f32|f16]: a paper-size
// weight file with random weights, for benchmarks and smoke tests when no trained model or PyTorch
// is at hand. Its outputs mean nothing; every tool that uses it says so.
#include <cstdio>

#include "commands.hpp"
#include "fusion/model/weight_writer.hpp"

namespace fusion::cli {
namespace {

struct RandomOptions {
  std::string out, kind = "fusion", dtype = "f32";
  std::uint32_t seed = 1;
};

void run_random(const RandomOptions& o) {
  const ModelKind kind = o.kind == "laser" ? ModelKind::laser : o.kind == "camera" ? ModelKind::camera : ModelKind::fusion;
  const ModelConfig config = paper_config(kind);
  const auto bytes = write_weight_file(config, random_weights(config, o.seed), o.dtype == "f16" ? TensorDtype::f16 : TensorDtype::f32);
  save_weight_file(o.out, bytes);
  std::printf("%s: paper-size %s model with RANDOM weights (seed %u, %s), %zu bytes\n", o.out.c_str(), o.kind.c_str(),
              o.seed, o.dtype.c_str(), bytes.size());
}

}  // namespace

void add_random_weights_command(CLI::App& app, const CliContext& context) {
  auto opts = std::make_shared<RandomOptions>();
  CLI::App* cmd = app.add_subcommand("random-weights", "Write a paper-size weight file with random weights");
  cmd->add_option("out", opts->out, "output weight file")->required();
  cmd->add_option("--kind", opts->kind, "model kind")->check(CLI::IsMember({"fusion", "laser", "camera"}))->capture_default_str();
  cmd->add_option("--dtype", opts->dtype, "storage dtype")->check(CLI::IsMember({"f32", "f16"}))->capture_default_str();
  cmd->add_option("--seed", opts->seed, "random seed")->capture_default_str();
  cmd->callback([opts, context] {
    if (!context.parse_only) run_random(*opts);
  });
}

}  // namespace fusion::cli
