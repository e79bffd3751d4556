// fusion_bench: per-frame latency of the fusion-v1 engine, in tiers (style notes):
//   fma_peak/<isa>/threads:T       register-only FMA loop: the ceiling the other figures are read against
//   kernel/<name>                  each conv micro-kernel of the registry (kernel_registry.hpp) this CPU
//                                  runs, f32, bf16 and int8 alike: one full MR x NR tile over K = 3 x 384
//                                  (a 3x3 kernel over 128 channels), one thread, GFLOP/s and share of
//                                  the measured 1-thread peak of its path
//   layer/<name>/<isa>             each conv and linear layer of the paper network, 2 threads, GFLOP/s
//                                  and share of the measured 2-thread peak
//   layer_winograd/<name>/<isa>    the conv layers Winograd F(4x4, 3x3) applies to (direct FLOPs)
//   layer_bf16/<name>/avx512bf16   the camera conv layers in bf16 (direct_conv.hpp), 2 threads
//   layer_winograd_bf16/<name>/avx512bf16  the camera conv layers Winograd F(2x2, 3x3) in bf16
//                                  applies to (winograd_conv.hpp; GFLOP/s counts the direct FLOPs)
//   layer_bf16/<name>/amxbf16     the same on Intel AMX tiles, the layers with Cin % 32 == 0 (AMX CPUs)
//   layer_int8/<name>/<set>        the camera conv layers with Cin % 4 == 0 in int8 (direct_conv.hpp),
//                                  u8 in and out, 2 threads, on every int8 instruction set this CPU runs
//                                  (avx512vnni, avxvnni, avx2; amxint8: on AMX tiles, Cin % 64 == 0);
//                                  GFLOP/s counts the same FLOPs as fp32
//   frame/<isa>/threads:T          the whole frame (both CNNs, linears, heads, decoding), warm weights
//   frame_direct/<isa>/threads:T   the same without Winograd (--conv direct)
//   frame_bf16/avx512/threads:T    the same with the camera convolutions in bf16 (AVX512_BF16 CPUs)
//   frame_bf16_direct/avx512/threads:T  the same without Winograd F(2x2) in bf16 (--conv direct)
//   frame_int8/<isa>/threads:T     the same in int8 (avx512: AVX512-VNNI where the CPU has it; avx2:
//                                  AVX-VNNI, else AVX2; random weights get timing-only ranges,
//                                  FUSION_BENCH_WEIGHTS must be a calibrated file)
//   frame_profile/<isa>/threads:2  per-layer ms inside the real frame (Network::set_profiling);
//                                  frame_profile_bf16{,_direct,_winograd}: bf16 with each --conv
//   frame_cold/<isa>/threads:T     the same, cycling through 4 copies of the network (4 x ~80 MB),
//                                  so weights come from memory as on a loaded ECU
//   frame_tail/<isa>/threads:2     1000 frames timed one by one: p50, p99 and max (ms) as counters
//   frame_tail_bf16/, frame_tail_int8/  the same in bf16 (AVX512_BF16) and int8 (a calibrated file);
//     FUSION_BENCH_TAIL_PERIOD_MS=P: one frame every P ms, each timed from its tick (the wake-up included)
//     FUSION_BENCH_TAIL_BLOCK_FRAMES=B: also p50 / p99 per block of B frames in run order (stderr)
//   preprocess/..., end_to_end/... pre-processing and PNG-to-estimate frames (preprocessing_bench.cpp)
// Every kernel path this machine can run is registered (AVX-512 and AVX2 side by side).
// Weights: FUSION_BENCH_WEIGHTS=path.fwt (e.g. exported from PyTorch), else paper-size random ones.
// FUSION_BENCH_AMX=0: the bf16 and int8 frame tiers without Intel AMX, where the CPU has it (to compare).
// FUSION_BENCH_TRACE_MARKER=PATH (e.g. /sys/kernel/tracing/trace_marker): frame_tail/ writes
// "fusion_frame begin I" and "fusion_frame end I MS" there around each frame, so that a scheduler
// trace (sched_switch, sched_wakeup) shows what ran on each CPU during the slow ones.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "fusion/kernels/conv2d.hpp"
#include "fusion/kernels/cpu_features.hpp"
#include "fusion/kernels/linear.hpp"
#include "fusion/kernels/worker_pool.hpp"
#include "kernels/direct_conv.hpp"
#include "kernels/kernel_registry.hpp"
#include "kernels/kernel_table.hpp"
#include "kernels/winograd_conv.hpp"
#include "fusion/model/network.hpp"
#include "fusion/model/weight_file.hpp"
#include "fusion/model/weight_writer.hpp"

using namespace fusion;

namespace {

const WeightFile& bench_weights() {
  static const WeightFile wf = [] {
    if (const char* path = std::getenv("FUSION_BENCH_WEIGHTS")) return WeightFile::load(path);
    ModelConfig c = paper_config(ModelKind::fusion);
    // int8 ranges for timing only (the arithmetic does not depend on them): [-1, 8] for every layer.
    for (std::size_t j = 0; j < c.camera_activation_ranges.size(); ++j) c.camera_activation_ranges[j] = j % 2 ? 8.0f : -1.0f;
    return WeightFile::parse(write_weight_file(c, random_weights(c, 1)), "paper-size random weights");
  }();
  return wf;
}

bool int8_frames(Isa isa) { return kernel_table(isa).of(ElementType::int8).runs && bench_weights().config().has_camera() && bench_weights().config().int8_calibrated(); }

struct FrameData {
  std::vector<float> scan_prev, scan_curr;
  std::vector<std::uint8_t> image_prev, image_curr;
  FrameInput input() const { return {scan_prev, scan_curr, image_prev, image_curr}; }
};

FrameData random_frame(const ModelConfig& c, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> range(0.0f, 80.0f);
  FrameData f;
  f.scan_prev.resize(c.laser_length);
  f.scan_curr.resize(c.laser_length);
  for (float& r : f.scan_prev) r = range(rng);
  for (float& r : f.scan_curr) r = range(rng);
  f.image_prev.resize(std::size_t(c.camera_height) * c.camera_width * 3);
  f.image_curr.resize(f.image_prev.size());
  for (auto& p : f.image_prev) p = std::uint8_t(rng());
  for (auto& p : f.image_curr) p = std::uint8_t(rng());
  return f;
}

double measured_peak_gflops(Isa isa, int threads) {
  static std::map<std::pair<int, int>, double> cache;
  const auto key = std::make_pair(int(isa), threads);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const KernelTable& kt = kernel_table(isa);
  const std::size_t iterations = 20'000'000;
  double best = 0.0;
  for (int rep = 0; rep < 3; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    float sink = 0.0f;
#pragma omp parallel num_threads(threads) reduction(+ : sink)
    sink += kt.fma_peak.fn(iterations);
    benchmark::DoNotOptimize(sink);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, double(iterations) * double(kt.fma_peak_flops_per_iteration) * threads / s * 1e-9);
  }
  return cache[key] = best;
}

void bm_fma_peak(benchmark::State& state, Isa isa, int threads) {
  const KernelTable& kt = kernel_table(isa);
  const std::size_t iterations = 10'000'000;
  for (auto _ : state) {
    float sink = 0.0f;
#pragma omp parallel num_threads(threads) reduction(+ : sink)
    sink += kt.fma_peak.fn(iterations);
    benchmark::DoNotOptimize(sink);
  }
  state.counters["GFLOP/s"] = benchmark::Counter(double(iterations) * double(kt.fma_peak_flops_per_iteration) * threads *
                                                     double(state.iterations()) * 1e-9,
                                                 benchmark::Counter::kIsRate);
}

// FUSION_BENCH_AMX=0: the bf16 and int8 frames without AMX (NetworkOptions::amx).
bool bench_amx() {
  const char* env = std::getenv("FUSION_BENCH_AMX");
  return !(env && std::string(env) == "0");
}

void set_frame_counters(benchmark::State& state, const Network& net) {
  state.counters["GFLOP/s"] =
      benchmark::Counter(double(net.flops_per_frame()) * double(state.iterations()) * 1e-9, benchmark::Counter::kIsRate);
}

void bm_frame(benchmark::State& state, Isa isa, int threads, Precision precision, ConvSelection conv) {
  Network net(bench_weights(), NetworkOptions{threads, true, isa, precision, conv, bench_amx()});
  const FrameData frame = random_frame(net.config(), 7);
  net.run(frame.input());
  for (auto _ : state) benchmark::DoNotOptimize(net.run(frame.input()).translation.soft);
  set_frame_counters(state, net);
  state.SetLabel(kernel_table(isa).of(ElementType::f32).conv[0].name);
}

// The frame with per-layer timing on: each layer's mean ms inside the real frame, as counters.
void bm_frame_profile(benchmark::State& state, Isa isa, int threads, Precision precision, ConvSelection conv) {
  Network net(bench_weights(), NetworkOptions{threads, true, isa, precision, conv, bench_amx()});
  net.set_profiling(true);
  const FrameData frame = random_frame(net.config(), 7);
  net.run(frame.input());
  std::map<std::string, double> total;
  for (auto _ : state) {
    benchmark::DoNotOptimize(net.run(frame.input()).translation.soft);
    for (const auto& t : net.last_timings()) total[t.name] += t.ms;
  }
  for (const auto& [name, ms] : total) state.counters[name] = ms / double(state.iterations());
}

void bm_frame_cold(benchmark::State& state, Isa isa, int threads) {
  std::vector<std::unique_ptr<Network>> nets;
  for (int i = 0; i < 4; ++i) nets.push_back(std::make_unique<Network>(bench_weights(), NetworkOptions{threads, true, isa}));
  const FrameData frame = random_frame(nets[0]->config(), 7);
  std::size_t next = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(nets[next]->run(frame.input()).translation.soft);
    next = (next + 1) % nets.size();
  }
  set_frame_counters(state, *nets[0]);
}

// FUSION_BENCH_TAIL_BLOCK_FRAMES=B: frame_tail also cuts its frames, in run order, into blocks of B
// and prints each block's p50 and p99 on stderr, with the first and the last block's p99 / p50 as
// counters: a tail that grows over a long run on a quiet machine is the machine's drift
// (docs/performance.md; bench/cpu_speed_probe), not the frame's own spread.
void report_tail_blocks(benchmark::State& state, const std::vector<double>& ms_in_order) {
  const char* env = std::getenv("FUSION_BENCH_TAIL_BLOCK_FRAMES");
  if (!env) return;
  char* end = nullptr;
  const long block = std::strtol(env, &end, 10);
  if (end == env || *end != '\0' || block < 100 || std::size_t(block) > ms_in_order.size()) {
    state.SkipWithError(("FUSION_BENCH_TAIL_BLOCK_FRAMES: expected a whole number of frames in [100, " +
                         std::to_string(ms_in_order.size()) + "] (the run's frames), found '" + std::string(env) + "'").c_str());
    return;
  }
  std::vector<double> ratios;
  for (std::size_t b = 0; b + std::size_t(block) <= ms_in_order.size(); b += std::size_t(block)) {
    std::vector<double> v(ms_in_order.begin() + long(b), ms_in_order.begin() + long(b) + block);
    std::sort(v.begin(), v.end());
    const double p50 = v[v.size() / 2], p99 = v[v.size() * 99 / 100];
    ratios.push_back(p99 / p50);
    std::fprintf(stderr, "frame_tail block %zu (frames %zu-%zu): p50 %.3f ms, p99 %.3f ms, p99 / p50 %.3f\n",
                 b / std::size_t(block), b, b + std::size_t(block) - 1, p50, p99, p99 / p50);
  }
  state.counters["first_block_p99_over_p50"] = ratios.front();
  state.counters["last_block_p99_over_p50"] = ratios.back();
}

void bm_frame_tail(benchmark::State& state, Isa isa, int threads, Precision precision) {
  Network net(bench_weights(), NetworkOptions{threads, true, isa, precision, ConvSelection::automatic, bench_amx()});
  const FrameData frame = random_frame(net.config(), 7);
  for (int i = 0; i < 10; ++i) net.run(frame.input());
  const std::uint64_t rescues_before = threads > 1 ? WorkerPool::for_this_thread(threads).rescues() : 0;
  const std::uint64_t moves_before = threads > 1 ? WorkerPool::for_this_thread(threads).caller_moves() : 0;
  // FUSION_BENCH_TAIL_FRAMES: how many (default 1000; bench/contention.sh takes fewer per condition).
  const char* env = std::getenv("FUSION_BENCH_TAIL_FRAMES");
  const int frames = env && std::atoi(env) > 0 ? std::atoi(env) : 1000;
  const char* marker_path = std::getenv("FUSION_BENCH_TRACE_MARKER");
  FILE* marker = marker_path ? std::fopen(marker_path, "w") : nullptr;
  if (marker_path && !marker) state.SkipWithError(("FUSION_BENCH_TRACE_MARKER: cannot open " + std::string(marker_path)).c_str());
  // FUSION_BENCH_TAIL_PERIOD_MS: frames on a sensor's clock instead of back to back: the thread
  // sleeps until each tick (every PERIOD ms) and a frame's time runs from its tick, so that it
  // counts how late the thread woke (e.g. behind a neighbour holding the CPU) as the ECU sees it.
  const char* period_env = std::getenv("FUSION_BENCH_TAIL_PERIOD_MS");
  const double period_ms = period_env ? std::atof(period_env) : 0.0;
  if (period_env && !(period_ms > 0.0 && period_ms <= 10000.0))
    state.SkipWithError(("FUSION_BENCH_TAIL_PERIOD_MS: expected a period in ms in (0, 10000], found '" +
                         std::string(period_env) + "'").c_str());
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double, std::milli>(period_ms));
  std::vector<double> ms;
  for (auto _ : state) {
    ms.clear();
    ms.reserve(std::size_t(frames));
    auto tick = std::chrono::steady_clock::now() + period;
    for (int i = 0; i < frames; ++i) {
      if (period_ms > 0) std::this_thread::sleep_until(tick);
      if (marker) std::fprintf(marker, "fusion_frame begin %d\n", i), std::fflush(marker);
      const auto t0 = period_ms > 0 ? tick : std::chrono::steady_clock::now();
      tick += period;
      benchmark::DoNotOptimize(net.run(frame.input()).translation.soft);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      if (marker) std::fprintf(marker, "fusion_frame end %d %.3f\n", i, ms.back()), std::fflush(marker);
    }
  }
  if (marker) std::fclose(marker);
  if (ms.empty()) return;  // skipped with an error (a bad FUSION_BENCH_TRACE_MARKER or period): no frames
  report_tail_blocks(state, ms);
  double sum = 0;
  for (double x : ms) sum += x;
  state.counters["mean_ms"] = sum / double(ms.size());
  std::sort(ms.begin(), ms.end());
  state.counters["p50_ms"] = ms[ms.size() / 2];
  state.counters["p99_ms"] = ms[ms.size() * 99 / 100];
  state.counters["max_ms"] = ms.back();
  state.counters["frames"] = double(ms.size());
  // How often a worker that made no progress was moved to the caller's CPU.
  state.counters["rescues"] = threads > 1 ? double(WorkerPool::for_this_thread(threads).rescues() - rescues_before) : 0.0;
  // How often a worker with nothing left moved a caller that was not running to its CPU.
  state.counters["caller_moves"] = threads > 1 ? double(WorkerPool::for_this_thread(threads).caller_moves() - moves_before) : 0.0;
}

// One conv layer of the paper network with its real shape, random weights and inputs, 2 threads, in
// the element type of `kernels` (a path's selection, or one instruction set's: element_kernels_of);
// direct (on AMX where `amx` and the shape allow), or Winograd (layer_winograd/: f32 F(4x4), bf16
// F(2x2), 3x3 stride 1 and 5x5 stride 2). GFLOP/s counts the direct FLOPs.
void bm_conv_layer(benchmark::State& state, Isa isa, ElementKernels kernels, Conv2dShape shape, std::size_t h,
                   std::size_t w, int threads, ConvAlgorithm algorithm, bool amx) {
  const ElementType e = kernels.element;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> dist(-0.1f, 0.1f);
  std::vector<float> weight(shape.out_channels * shape.in_channels * shape.kernel_h * shape.kernel_w), bias(shape.out_channels);
  for (float& x : weight) x = dist(rng);
  const QuantParams q = QuantParams::from_range(-0.1f, 1.0f);
  std::unique_ptr<DirectConv> direct;
  std::unique_ptr<WinogradConv> winograd;
  if (algorithm == ConvAlgorithm::winograd)
    winograd = std::make_unique<WinogradConv>(kernels, shape, weight.data(), bias.data(), Activation::leaky_relu, 0.1f, h, w);
  else
    direct = std::make_unique<DirectConv>(kernels, shape, weight.data(), bias.data(), Activation::leaky_relu, 0.1f, q, amx);
  const std::size_t ho = conv_output_size(h, shape.kernel_h, shape.stride_h, shape.pad_h);
  const std::size_t wo = conv_output_size(w, shape.kernel_w, shape.stride_w, shape.pad_w);
  const std::size_t in_stride = (w + 2 * shape.pad_w) * shape.in_channels;
  const std::size_t in_size = (h + 2 * shape.pad_h) * in_stride, out_size = ho * wo * shape.out_channels;
  const std::size_t offset = shape.pad_h * in_stride + shape.pad_w * shape.in_channels, elem = element_size(e);
  AlignedFloats in((in_size * elem + 3) / 4 + 1), out((out_size * elem + 3) / 4 + 1);
  auto* in_bytes = reinterpret_cast<unsigned char*>(in.data());
  std::uniform_int_distribution<int> bytes(0, 255);
  for (std::size_t i = 0; i < in_size; ++i) {  // values of the element type (int8: any byte is a value)
    const float x = dist(rng);
    if (e == ElementType::f32) std::memcpy(in_bytes + 4 * i, &x, 4);
    else if (e == ElementType::bf16) reinterpret_cast<std::uint16_t*>(in_bytes)[i] = float_to_bf16(x);
    else in_bytes[i] = static_cast<std::uint8_t>(bytes(rng));
  }
  TensorView iv, ov;
  iv.data = in_bytes + offset * elem;
  iv.element = ov.element = e;
  iv.height = h, iv.width = w, iv.channels = shape.in_channels, iv.row_stride = in_stride, iv.quant = q;
  ov.data = out.data();
  ov.height = ho, ov.width = wo, ov.channels = shape.out_channels, ov.row_stride = wo * shape.out_channels, ov.quant = q;
  for (auto _ : state) {
    if (winograd) winograd->run(iv, ov, threads);
    else direct->run(iv, ov, threads);
    benchmark::ClobberMemory();
  }
  const double flops = 2.0 * double(ho * wo * shape.out_channels) * double(shape.in_channels * shape.kernel_h * shape.kernel_w);
  state.counters["GFLOP/s"] = benchmark::Counter(flops * double(state.iterations()) * 1e-9, benchmark::Counter::kIsRate);
  if (e == ElementType::f32) {
    state.counters["GFLOP"] = flops * 1e-9;
    state.counters["peak_GFLOP/s"] = measured_peak_gflops(isa, threads);
    state.counters["share_of_peak"] = benchmark::Counter(
        flops * double(state.iterations()) * 1e-9 / measured_peak_gflops(isa, threads), benchmark::Counter::kIsRate);
  }
  state.SetLabel(winograd ? winograd->kernel_name() : direct->kernel_name(ho * wo));
}

void bm_linear_layer(benchmark::State& state, Isa isa, std::size_t out, std::size_t in, int threads) {
  const KernelTable& kt = kernel_table(isa);
  std::vector<float> weight(out * in, 0.01f), bias(out, 0.0f), x(in, 1.0f), y(out);
  const Linear lin(kt, out, in, weight.data(), bias.data(), Activation::relu);
  for (auto _ : state) {
    lin.run(x.data(), y.data(), threads);
    benchmark::ClobberMemory();
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * double(out * in) * double(state.iterations()) * 1e-9, benchmark::Counter::kIsRate);
  state.counters["GB/s"] = benchmark::Counter(4.0 * double(out * in) * double(state.iterations()) * 1e-9, benchmark::Counter::kIsRate);
}

// One registered conv tile, repeated: operands in L1/L2 as inside a layer's N-major sweep.
void bm_kernel_tile(benchmark::State& state, const KernelEntry* e) {
  const std::size_t kernel_rows = 3, row_run = 384, stride = row_run + 64, k_total = kernel_rows * row_run;
  const std::size_t mr = e->mr, nr = e->nr, a_elems = (kernel_rows - 1) * stride + row_run;
  AlignedFloats a(mr * a_elems), panel(nr + k_total * nr), c(mr * nr), multiplier(nr);
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = 0.25f;      // reinterpreted as bf16 / u8: any bits do
  for (std::size_t i = 0; i < panel.size(); ++i) panel[i] = 0.125f;
  for (std::size_t i = 0; i < nr; ++i) multiplier[i] = 1e-3f;
  const std::size_t elem = element_size(e->element);
  const void* a_rows[kMaxMr];
  void* c_rows[kMaxMr];
  for (std::size_t i = 0; i < mr; ++i) {
    a_rows[i] = reinterpret_cast<const unsigned char*>(a.data()) + i * a_elems * elem;
    c_rows[i] = c.data() + i * nr;
  }
  const ConvTileFn tile = std::get<ConvTileFn>(e->fn);
  const ConvTileArgs args{a_rows, kernel_rows, row_run, stride, panel.data(),
                          e->element == ElementType::int8 ? multiplier.data() : nullptr, c_rows, ElementType::f32, 1.0f,
                          0.0f, mr, nr, Activation::relu, 0.0f};
  for (auto _ : state) {
    tile(args);
    benchmark::ClobberMemory();
  }
  const double flops = 2.0 * double(mr * nr * k_total);
  state.counters["GFLOP/s"] = benchmark::Counter(flops * double(state.iterations()) * 1e-9, benchmark::Counter::kIsRate);
  state.SetLabel(std::string(e->isa) + ", " + std::to_string(mr) + "x" + std::to_string(nr) + " tile; path peak " +
                 std::to_string(int(measured_peak_gflops(e->path, 1))) + " GFLOP/s fp32");
}

void register_all() {
  for (const KernelEntry& e : kernel_registry())
    if (e.op == KernelOp::conv_tile && e.runnable && (e.path != Isa::sse2 || std::getenv("FUSION_BENCH_SSE2")))
      benchmark::RegisterBenchmark(("kernel/" + std::string(e.name)).c_str(), bm_kernel_tile, &e)->Unit(benchmark::kMicrosecond);
  const ModelConfig c = bench_weights().config();
  for (Isa isa : runnable_isas()) {
    if (isa == Isa::sse2 && !std::getenv("FUSION_BENCH_SSE2")) continue;  // the fallback is not a product path
    const std::string n(isa_name(isa));
    for (int t : {1, 2}) {
      benchmark::RegisterBenchmark(("fma_peak/" + n + "/threads:" + std::to_string(t)).c_str(), bm_fma_peak, isa, t)
          ->Unit(benchmark::kMillisecond)->UseRealTime();
      benchmark::RegisterBenchmark(("frame/" + n + "/threads:" + std::to_string(t)).c_str(), bm_frame, isa, t, Precision::f32,
                                   ConvSelection::automatic)
          ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
      // The same frame without Winograd (--conv direct): what winograd_conv.hpp saves, side by side.
      benchmark::RegisterBenchmark(("frame_direct/" + n + "/threads:" + std::to_string(t)).c_str(), bm_frame, isa, t,
                                   Precision::f32, ConvSelection::direct)
          ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
      if (isa == Isa::avx512 && kernel_table(isa).of(ElementType::bf16).runs && c.has_camera()) {
        benchmark::RegisterBenchmark(("frame_bf16/" + n + "/threads:" + std::to_string(t)).c_str(), bm_frame, isa, t,
                                     Precision::bf16, ConvSelection::automatic)
            ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
        // bf16 without Winograd F(2x2) (--conv direct): what winograd_conv.hpp saves, side by side.
        benchmark::RegisterBenchmark(("frame_bf16_direct/" + n + "/threads:" + std::to_string(t)).c_str(), bm_frame, isa,
                                     t, Precision::bf16, ConvSelection::direct)
            ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
      }
      if (int8_frames(isa))
        benchmark::RegisterBenchmark(("frame_int8/" + n + "/threads:" + std::to_string(t)).c_str(), bm_frame, isa, t,
                                     Precision::int8, ConvSelection::automatic)
            ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
      benchmark::RegisterBenchmark(("frame_cold/" + n + "/threads:" + std::to_string(t)).c_str(), bm_frame_cold, isa, t)
          ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
    }
    benchmark::RegisterBenchmark(("frame_profile/" + n + "/threads:2").c_str(), bm_frame_profile, isa, 2, Precision::f32,
                                 ConvSelection::automatic)
        ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
    if (isa == Isa::avx512 && kernel_table(isa).of(ElementType::bf16).runs && c.has_camera())
      for (ConvSelection conv : {ConvSelection::automatic, ConvSelection::direct, ConvSelection::winograd})
        for (int t : {1, 2}) {
          if (t == 1 && conv != ConvSelection::automatic) continue;  // threads:1 only for the shipped selection
          benchmark::RegisterBenchmark(("frame_profile_bf16" + std::string(conv == ConvSelection::automatic ? "" : "_") +
                                        std::string(conv == ConvSelection::automatic ? "" : conv_selection_name(conv)) + "/" +
                                        n + "/threads:" + std::to_string(t)).c_str(),
                                       bm_frame_profile, isa, t, Precision::bf16, conv)
              ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
        }
    if (int8_frames(isa))
      benchmark::RegisterBenchmark(("frame_profile_int8/" + n + "/threads:2").c_str(), bm_frame_profile, isa, 2,
                                   Precision::int8, ConvSelection::automatic)
          ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
    for (int t : {1, 2}) {
      benchmark::RegisterBenchmark(("frame_tail/" + n + "/threads:" + std::to_string(t)).c_str(), bm_frame_tail, isa, t,
                                   Precision::f32)
          ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
      if (isa == Isa::avx512 && kernel_table(isa).of(ElementType::bf16).runs && c.has_camera())
        benchmark::RegisterBenchmark(("frame_tail_bf16/" + n + "/threads:" + std::to_string(t)).c_str(), bm_frame_tail,
                                     isa, t, Precision::bf16)
            ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
      if (int8_frames(isa))
        benchmark::RegisterBenchmark(("frame_tail_int8/" + n + "/threads:" + std::to_string(t)).c_str(), bm_frame_tail,
                                     isa, t, Precision::int8)
            ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
    }
    if (c.has_camera()) {
      std::size_t h = c.camera_height, w = c.camera_width, cin = c.camera_channels;
      for (std::size_t i = 0; i < kCameraConvCount; ++i) {
        const CameraConvSpec& s = c.camera_convs[i];
        const Conv2dShape shape{cin, s.out_channels, s.kernel, s.kernel, s.stride, s.stride, s.padding, s.padding};
        const std::string layer = "camera." + std::string(kCameraConvNames[i]);
        auto add = [&](const std::string& name, const ElementKernels& k, ConvAlgorithm algorithm, bool amx) {
          benchmark::RegisterBenchmark(name.c_str(), bm_conv_layer, isa, k, shape, h, w, 2, algorithm, amx)
              ->Unit(benchmark::kMicrosecond)->UseRealTime();
        };
        const ElementKernels& f32 = kernel_table(isa).of(ElementType::f32);
        add("layer/" + layer + "/" + n, f32, ConvAlgorithm::direct, false);
        if (WinogradConv::applies(shape, ElementType::f32, h, w))
          add("layer_winograd/" + layer + "/" + n, f32, ConvAlgorithm::winograd, false);
        if (isa == Isa::avx512) {
          const ElementKernels& bf16 = kernel_table(isa).of(ElementType::bf16);
          if (bf16.runs && cin % 2 == 0) add("layer_bf16/" + layer + "/avx512bf16", bf16, ConvAlgorithm::direct, false);
          if (bf16.amx && DirectConv::amx_applies(shape, ElementType::bf16))
            add("layer_bf16/" + layer + "/amxbf16", bf16, ConvAlgorithm::direct, true);
          if (bf16.runs && WinogradConv::applies(shape, ElementType::bf16, h, w))
            add("layer_winograd_bf16/" + layer + "/avx512bf16", bf16, ConvAlgorithm::winograd, false);
          // Every int8 instruction set this CPU can run, whichever a path would pick (the AVX2 one
          // is the fallback of CPUs without VNNI; here it can only be timed this way).
          std::vector<std::string_view> sets;  // the registry's runnable int8 instruction sets, each once
          for (const KernelEntry& e : kernel_registry())
            if (e.op == KernelOp::conv_tile && e.element == ElementType::int8 && e.runnable &&
                std::find(sets.begin(), sets.end(), e.isa) == sets.end())
              sets.push_back(e.isa);
          for (std::string_view set : sets) {
            const ElementKernels int8 = element_kernels_of(isa, ElementType::int8, set);  // copied into each benchmark
            if (!int8.runs || cin % 4 != 0) continue;
            add("layer_int8/" + layer + "/" + std::string(set), int8, ConvAlgorithm::direct, false);
            if (int8.amx && DirectConv::amx_applies(shape, ElementType::int8))
              add("layer_int8/" + layer + "/amxint8", int8, ConvAlgorithm::direct, true);
          }
        }
        h = conv_output_size(h, s.kernel, s.stride, s.padding);
        w = conv_output_size(w, s.kernel, s.stride, s.padding);
        cin = s.out_channels;
      }
      benchmark::RegisterBenchmark(("layer/camera.fc/" + n).c_str(), bm_linear_layer, isa, std::size_t(c.camera_features),
                                   h * w * cin, 2)
          ->Unit(benchmark::kMicrosecond)->UseRealTime();
    }
    if (c.has_laser()) {
      std::size_t length = c.laser_length, cin = c.laser_channels;
      const auto sizes = laser_layer_sizes(c);
      for (std::size_t i = 0; i < kLaserConvCount; ++i) {
        const LaserConvSpec& s = c.laser_convs[i];
        const Conv2dShape shape{cin, s.out_channels, 1, s.kernel, 1, s.stride, 0, s.padding};
        benchmark::RegisterBenchmark(("layer/laser.conv" + std::to_string(i + 1) + "/" + n).c_str(), bm_conv_layer, isa,
                                     kernel_table(isa).of(ElementType::f32), shape, std::size_t(1), length, 2,
                                     ConvAlgorithm::direct, false)
            ->Unit(benchmark::kMicrosecond)->UseRealTime();
        length = sizes[i].width;
        cin = s.out_channels;
      }
      benchmark::RegisterBenchmark(("layer/laser.fc/" + n).c_str(), bm_linear_layer, isa, std::size_t(c.laser_features),
                                   length * cin, 2)
          ->Unit(benchmark::kMicrosecond)->UseRealTime();
    }
  }
}

}  // namespace

namespace fusion::bench {
const WeightFile& bench_weights_for_preprocessing() { return bench_weights(); }
void register_preprocessing_benchmarks();  // preprocessing_bench.cpp
}  // namespace fusion::bench

int main(int argc, char** argv) {
  register_all();
#ifdef FUSION_BENCH_WITH_DATA
  fusion::bench::register_preprocessing_benchmarks();
#endif
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::AddCustomContext("weights", std::getenv("FUSION_BENCH_WEIGHTS") ? std::getenv("FUSION_BENCH_WEIGHTS")
                                                                             : "paper-size random weights (seed 1)");
  benchmark::AddCustomContext("kernel_path_detected", std::string(isa_name(detect_isa())));
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
