// The 3D chance constraint against 10^7-sample seeded Monte Carlo (too slow for CI; the tests
// run 4e5-sample versions). Prints the markdown table of docs/method.md, "3D chance constraint":
// for each volume, sigma ratio s_v / s_h and epsilon, the safety distance, the risk the code
// computes there and the Monte Carlo rate with its binomial standard error.
// Usage: ecaso_chance3d_monte_carlo [samples]   (default 10000000)
#include "chance/chance3d.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>

namespace {

using ecaso::CylinderMinima;
using ecaso::RelativeSigma3;

struct Rate {
  double p, standard_error;
};

template <class Inside>
Rate Sample(double d_h, double d_v, RelativeSigma3 s, std::int64_t samples, std::uint64_t seed, Inside inside) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::int64_t hits = 0;
  for (std::int64_t i = 0; i < samples; ++i) {
    const double x = d_h + s.horizontal * normal(rng), y = s.horizontal * normal(rng), z = d_v + s.vertical * normal(rng);
    hits += inside(x, y, z) ? 1 : 0;
  }
  const double p = static_cast<double>(hits) / static_cast<double>(samples);
  return {p, std::sqrt(p * (1.0 - p) / static_cast<double>(samples))};
}

void Row(const char* volume, const char* where, double ratio, double eps, double distance, double d_h, double d_v,
         double computed, Rate mc) {
  std::printf("| %s | %s | %.1f | %.2f | %.4f | %.4f | %.4f | %.6f | %.6f ± %.6f | %+.1f |\n", volume, where, ratio, eps,
              distance, d_h, d_v, computed, mc.p, mc.standard_error, (mc.p - computed) / mc.standard_error);
}

}  // namespace

int main(int argc, char** argv) {
  const std::int64_t samples = argc > 1 ? std::atoll(argv[1]) : 10'000'000;
  std::uint64_t seed = 1001;
  std::printf("%lld samples a row\n\n", static_cast<long long>(samples));
  std::printf("| volume | separation | s_v/s_h | eps | distance (m) | d_h (m) | d_v (m) | computed risk | Monte Carlo | z |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  const double d_th = 1.0;
  // s_h = 0.5 m (both epsilons have roots) and s_h = sqrt(2) m (sigma 1 m per UAV: only eps = 0.01 has one).
  for (double s_h : {0.5, std::numbers::sqrt2}) {
    for (double ratio : {1.0, 1.5, 2.0}) {
      const RelativeSigma3 s{s_h, s_h * ratio};
      auto sphere = [&](double x, double y, double z) { return x * x + y * y + z * z <= d_th * d_th; };
      for (double eps : {0.1, 0.01}) {
        for (double elevation : {0.0, std::numbers::pi / 4.0, std::numbers::pi / 2.0}) {
          const ecaso::SafetyDistance3 sd = ecaso::SphereSafetyDistance(eps, s, d_th, elevation);
          if (!sd.has_root) continue;
          const double d_h = sd.distance * std::cos(elevation), d_v = sd.distance * std::sin(elevation);
          char where[64];
          std::snprintf(where, sizeof where, "s_h %.3f, elevation %.0f°", s_h, elevation * 180.0 / std::numbers::pi);
          Row("sphere", where, ratio, eps, sd.distance, d_h, d_v, ecaso::SphereCollisionProbability(d_h, d_v, s, d_th),
              Sample(d_h, d_v, s, samples, seed++, sphere));
        }
        const ecaso::SphereWorstDirection worst = ecaso::SphereSafetyDistanceAllDirections(eps, s, d_th);
        if (worst.safety.has_root) {
          const double r = ecaso::SphereLeanProofDistance(eps, s, d_th) - d_th;
          auto within = [&](double x, double y, double z) { return x * x + y * y + z * z <= r * r; };
          char where[64];
          std::snprintf(where, sizeof where, "s_h %.3f, lean-proof, P(length of e > r)", s_h);
          Row("sphere", where, ratio, eps, r + d_th, 0.0, 0.0, eps, [&] {
            Rate in = Sample(0.0, 0.0, s, samples, seed++, within);
            return Rate{1.0 - in.p, in.standard_error};
          }());
        }
      }
    }
  }
  const CylinderMinima c{1.0, 0.6};
  for (double ratio : {1.0, 1.5, 2.0}) {
    const RelativeSigma3 s{0.5, 0.5 * ratio};
    auto cylinder = [&](double x, double y, double z) {
      return x * x + y * y <= c.horizontal * c.horizontal && std::abs(z) <= c.vertical;
    };
    for (double eps : {0.1, 0.01}) {
      for (double d_v : {0.0, 0.5}) {
        const ecaso::SafetyDistance3 sd = ecaso::CylinderHorizontalDistance(eps, s, c, d_v);
        if (!sd.has_root) continue;
        char where[64];
        std::snprintf(where, sizeof where, "horizontal at d_v %.1f", d_v);
        Row("cylinder 1 x 0.6", where, ratio, eps, sd.distance, sd.distance, d_v,
            ecaso::CylinderCollisionProbability(sd.distance, d_v, s, c), Sample(sd.distance, d_v, s, samples, seed++, cylinder));
      }
      for (double d_h : {0.0, 0.8}) {
        const ecaso::SafetyDistance3 sd = ecaso::CylinderVerticalGap(eps, s, c, d_h);
        if (!sd.has_root) continue;
        char where[64];
        std::snprintf(where, sizeof where, "vertical at d_h %.1f", d_h);
        Row("cylinder 1 x 0.6", where, ratio, eps, sd.distance, d_h, sd.distance,
            ecaso::CylinderCollisionProbability(d_h, sd.distance, s, c), Sample(d_h, sd.distance, s, samples, seed++, cylinder));
      }
    }
  }
  return 0;
}
