// Cost of the 3D chance constraint (engine/src/chance/chance3d.h) beside the 2D Rice forms, at
// the default 3D sigmas: 1 m per UAV horizontally and 1.5 m vertically (relative sigmas
// sqrt(2) and 1.5 sqrt(2) m), D_th = 1 m, eps = 0.01. Offsets and elevations cycle through a
// small set so that no call repeats the previous one's arguments.
#include "chance/chance3d.h"
#include "ecaso/chance.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>

namespace {

constexpr double kSh = 1.4142135623730951;
constexpr ecaso::RelativeSigma3 kSigma{kSh, 1.5 * kSh};
constexpr double kDth = 1.0;
constexpr double kEpsilon = 0.01;
constexpr ecaso::CylinderMinima kCylinder{1.0, 0.6};
constexpr double kOffsets[] = {0.4, 1.1, 2.3, 3.2, 4.5, 0.9, 2.8, 1.7};
constexpr std::size_t kOffsetCount = sizeof(kOffsets) / sizeof(kOffsets[0]);

void BM_Chance2dProbability(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(ecaso::CollisionProbability(kOffsets[i++ % kOffsetCount], kSh, kDth));
}
BENCHMARK(BM_Chance2dProbability);

void BM_Chance2dSafetyDistance(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(ecaso::ComputeSafetyDistance(kEpsilon * (1.0 + 0.01 * static_cast<double>(i++ % 8)), kSh, kDth));
}
BENCHMARK(BM_Chance2dSafetyDistance);

void BM_SphereProbability(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state) {
    const double d_h = kOffsets[i % kOffsetCount], d_v = kOffsets[(i + 3) % kOffsetCount];
    ++i;
    benchmark::DoNotOptimize(ecaso::SphereCollisionProbability(d_h, d_v, kSigma, kDth));
  }
}
BENCHMARK(BM_SphereProbability)->Unit(benchmark::kMicrosecond);

void BM_SphereSafetyDistance(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(ecaso::SphereSafetyDistance(kEpsilon, kSigma, kDth, 0.2 * static_cast<double>(i++ % 8)));
}
BENCHMARK(BM_SphereSafetyDistance)->Unit(benchmark::kMicrosecond);

void BM_SphereSafetyTableBuild(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(ecaso::SphereSafetyTable(kEpsilon, kSigma, kDth));
}
BENCHMARK(BM_SphereSafetyTableBuild)->Unit(benchmark::kMillisecond);

void BM_SphereSafetyTableAt(benchmark::State& state) {
  const ecaso::SphereSafetyTable table(kEpsilon, kSigma, kDth);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(table.At(0.19 * static_cast<double>(i++ % 9)));
}
BENCHMARK(BM_SphereSafetyTableAt);

void BM_SphereSafetyCacheHit(benchmark::State& state) {
  ecaso::SphereSafetyCache cache;
  cache.Get(kEpsilon, kSigma, kDth);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(cache.Get(kEpsilon, kSigma, kDth).At(0.19 * static_cast<double>(i++ % 9)));
}
BENCHMARK(BM_SphereSafetyCacheHit);

void BM_SphereLeanProofDistance(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(ecaso::SphereLeanProofDistance(kEpsilon, kSigma, kDth));
}
BENCHMARK(BM_SphereLeanProofDistance)->Unit(benchmark::kMicrosecond);

void BM_CylinderProbability(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state) {
    const double d_h = kOffsets[i % kOffsetCount], d_v = kOffsets[(i + 3) % kOffsetCount];
    ++i;
    benchmark::DoNotOptimize(ecaso::CylinderCollisionProbability(d_h, d_v, kSigma, kCylinder));
  }
}
BENCHMARK(BM_CylinderProbability);

void BM_CylinderHorizontalDistance(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(ecaso::CylinderHorizontalDistance(kEpsilon, kSigma, kCylinder, 0.3 * static_cast<double>(i++ % 8)));
}
BENCHMARK(BM_CylinderHorizontalDistance)->Unit(benchmark::kMicrosecond);

void BM_CylinderVerticalGap(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(ecaso::CylinderVerticalGap(kEpsilon, kSigma, kCylinder, 0.3 * static_cast<double>(i++ % 8)));
}
BENCHMARK(BM_CylinderVerticalGap)->Unit(benchmark::kMicrosecond);

}  // namespace
