// Google Benchmark of the camera effects chain (render/effects.h) on a 1920×1080 RGB frame.
// Budget (issue 4): full chain ≤ 30 ms on the 2-core reference machine.
//
//   cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPREFLIGHT_BUILD_BENCH=ON
//   cmake --build build -j2 --target preflight_effects_bench
//   build/bench/preflight_effects_bench --benchmark_counters_tabular=true
//
// BM_FullChain: the fused chain as the renderer runs it (argument = threads).
// BM_FullChainInto: the same writing into a reused output image (ApplyEffectsInto).
// BM_FullChainTimed: the same with a timings struct; counters give the per-effect split (ms).
// BM_Single/<effect>: one effect alone (2 threads), to see what each costs on its own.
// BM_JpegCodec/<codec>: the JPEG round trip through libjpeg directly vs through OpenCV.
// The fused chain runs its linear stages band by band, so BM_FullChain/2 is well below the sum of
// BM_FullChainTimed's split (which runs every effect as a whole-frame pass, for timing).
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "render/effects.h"
#include "sim/rng.h"

namespace preflight {
namespace {

constexpr int kW = 1920, kH = 1080;

const Image8& Frame() {
  static const Image8 im = [] {
    Image8 f{kW, kH, 3, std::vector<uint8_t>(static_cast<size_t>(kW) * kH * 3)};
    Rng rng(11);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const double base = 120 + 70 * std::sin(x * 0.01) * std::cos(y * 0.013) +
                            ((x / 64 + y / 64) % 2 ? 40 : -40) + 20 * (rng.Uniform() - 0.5);
        for (int c = 0; c < 3; ++c) {
          const double v = base + 15 * c;
          f.data[(static_cast<size_t>(y) * kW + x) * 3 + c] =
              static_cast<uint8_t>(v < 0 ? 0 : v > 255 ? 255 : v);
        }
      }
    return f;
  }();
  return im;
}

const std::vector<float>& Depth() {
  static const std::vector<float> d = [] {
    std::vector<float> v(static_cast<size_t>(kW) * kH);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) v[static_cast<size_t>(y) * kW + x] = 4.0f + 20.0f * x / kW;
    return v;
  }();
  return d;
}

// A plausible "everything on" tarmac frame: slightly out of focus, small pan motion, +0.7 EV
// with bloom, noisy sensor, mild cos⁴ vignetting, end-of-day bias/gain, JPEG 90.
EffectsParams Typical() {
  EffectsParams p;
  p.defocus_mode = DefocusMode::kUniform;
  p.defocus_radius_px = 2.5;
  p.motion_length_px = 6;
  p.motion_angle_deg = 10;
  p.exposure_ev = 0.7;
  p.bloom_strength = 0.5;
  p.bloom_radius_px = 8;
  p.full_well_e = 6000;
  p.read_noise_dn = 4;
  p.vignetting_mode = VignettingMode::kCos4;
  p.focal_length_px = 1817;  // 55.8° HFOV at 1920 px (SPEC §3, wide end)
  p.vignetting_strength = 0.5;
  p.bias = 0.45;
  p.gain = 0.45;
  p.jpeg_quality = 90;
  return p;
}

void BM_FullChain(benchmark::State& state) {
  const EffectsParams p = Typical();
  uint64_t seed = 1;
  for (auto _ : state) {
    Image8 out = ApplyEffects(Frame(), nullptr, p, seed++, nullptr, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(out.data.data());
  }
}
BENCHMARK(BM_FullChain)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same through ApplyEffectsInto with one output image reused across frames (a video loop;
// today's callers render one frame per call and use BM_FullChain's form).
void BM_FullChainInto(benchmark::State& state) {
  const EffectsParams p = Typical();
  uint64_t seed = 1;
  Image8 out;
  for (auto _ : state) {
    ApplyEffectsInto(Frame(), nullptr, p, seed++, &out, nullptr, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(out.data.data());
  }
}
BENCHMARK(BM_FullChainInto)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FullChainTimed(benchmark::State& state) {
  const EffectsParams p = Typical();
  EffectsTimings sum;
  uint64_t seed = 1;
  for (auto _ : state) {
    EffectsTimings t;
    Image8 out = ApplyEffects(Frame(), nullptr, p, seed++, &t, 2);
    benchmark::DoNotOptimize(out.data.data());
    sum.decode_ms += t.decode_ms;
    sum.defocus_ms += t.defocus_ms;
    sum.motion_ms += t.motion_ms;
    sum.exposure_ms += t.exposure_ms;
    sum.noise_ms += t.noise_ms;
    sum.vignetting_ms += t.vignetting_ms;
    sum.encode_ms += t.encode_ms;
    sum.bias_gain_ms += t.bias_gain_ms;
    sum.jpeg_ms += t.jpeg_ms;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["decode"] = sum.decode_ms / n;
  state.counters["defocus"] = sum.defocus_ms / n;
  state.counters["motion"] = sum.motion_ms / n;
  state.counters["exposure"] = sum.exposure_ms / n;
  state.counters["noise"] = sum.noise_ms / n;
  state.counters["vignet"] = sum.vignetting_ms / n;
  state.counters["encode"] = sum.encode_ms / n;
  state.counters["biasgain"] = sum.bias_gain_ms / n;
  state.counters["jpeg"] = sum.jpeg_ms / n;
}
BENCHMARK(BM_FullChainTimed)->Unit(benchmark::kMillisecond)->UseRealTime();

// One effect alone; the name says which.
void BM_Single(benchmark::State& state, EffectsParams p, bool depth) {
  uint64_t seed = 1;
  for (auto _ : state) {
    Image8 out = ApplyEffects(Frame(), depth ? &Depth() : nullptr, p, seed++, nullptr, 2);
    benchmark::DoNotOptimize(out.data.data());
  }
}

EffectsParams Only(void (*set)(EffectsParams*)) {
  EffectsParams p;
  set(&p);
  return p;
}

BENCHMARK_CAPTURE(BM_Single, defocus_r2_5, Only([](EffectsParams* p) {
  p->defocus_mode = DefocusMode::kUniform; p->defocus_radius_px = 2.5; }), false)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Single, defocus_r8, Only([](EffectsParams* p) {
  p->defocus_mode = DefocusMode::kUniform; p->defocus_radius_px = 8; }), false)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Single, defocus_depth_max6, Only([](EffectsParams* p) {
  p->defocus_mode = DefocusMode::kDepth; p->focus_distance_m = 8; p->aperture_diameter_m = 0.01;
  p->focal_length_px = 1817; p->defocus_max_radius_px = 6; }), true)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Single, motion_6, Only([](EffectsParams* p) {
  p->motion_length_px = 6; p->motion_angle_deg = 10; }), false)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Single, motion_20_45deg, Only([](EffectsParams* p) {
  p->motion_length_px = 20; p->motion_angle_deg = 45; }), false)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Single, exposure_bloom, Only([](EffectsParams* p) {
  p->exposure_ev = 0.7; p->bloom_strength = 0.5; p->bloom_radius_px = 8; }), false)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Single, noise, Only([](EffectsParams* p) {
  p->full_well_e = 6000; p->read_noise_dn = 4; }), false)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Single, vignetting, Only([](EffectsParams* p) {
  p->vignetting_mode = VignettingMode::kCos4; p->focal_length_px = 1817; }), false)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Single, bias_gain, Only([](EffectsParams* p) {
  p->bias = 0.45; p->gain = 0.45; }), false)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Single, jpeg90, Only([](EffectsParams* p) { p->jpeg_quality = 90; }), false)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// Step 7 alone through each codec implementation (same bytes; kOpenCv converts RGB<->BGR).
void BM_JpegCodec(benchmark::State& state, JpegCodec codec) {
  for (auto _ : state) {
    Image8 out = JpegRoundTrip(Frame(), 90, codec);
    benchmark::DoNotOptimize(out.data.data());
  }
}
BENCHMARK_CAPTURE(BM_JpegCodec, direct_libjpeg, JpegCodec::kAuto)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_JpegCodec, opencv, JpegCodec::kOpenCv)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace preflight

BENCHMARK_MAIN();
