#include "sweep_stats.h"

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace ecaso::sweep {
namespace {

double NormalQuantile975() {
  static const double z = boost::math::quantile(boost::math::normal(), 0.975);
  return z;
}

}  // namespace

SampleSummary Summarise(const std::vector<double>& values) {
  SampleSummary out;
  out.n = static_cast<int>(values.size());
  if (values.empty()) return out;
  out.mean = std::accumulate(values.begin(), values.end(), 0.0) / out.n;
  out.ci95 = {out.mean, out.mean};
  if (out.n < 2) return out;
  double squares = 0.0;
  for (double value : values) squares += (value - out.mean) * (value - out.mean);
  out.sd = std::sqrt(squares / (out.n - 1));
  const double t = boost::math::quantile(boost::math::students_t(out.n - 1), 0.975);
  const double half_width = t * out.sd / std::sqrt(static_cast<double>(out.n));
  out.ci95 = {out.mean - half_width, out.mean + half_width};
  return out;
}

Interval WilsonInterval95(std::int64_t successes, std::int64_t trials) {
  if (trials <= 0) return {0.0, 1.0};
  const double z = NormalQuantile975();
  const double n = static_cast<double>(trials);
  const double p = static_cast<double>(successes) / n;
  const double denominator = 1.0 + z * z / n;
  const double centre = (p + z * z / (2.0 * n)) / denominator;
  const double half_width = z * std::sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator;
  return {std::max(0.0, centre - half_width), std::min(1.0, centre + half_width)};
}

Interval ClusterRobustInterval95(const std::vector<std::int64_t>& successes, const std::vector<std::int64_t>& trials) {
  const std::size_t clusters = std::min(successes.size(), trials.size());
  double total_successes = 0.0, total_trials = 0.0;
  for (std::size_t i = 0; i < clusters; ++i) {
    total_successes += static_cast<double>(successes[i]);
    total_trials += static_cast<double>(trials[i]);
  }
  if (total_trials <= 0.0 || clusters < 2) return {0.0, 1.0};
  const double rate = total_successes / total_trials;
  double residuals = 0.0;
  for (std::size_t i = 0; i < clusters; ++i) {
    const double residual = static_cast<double>(successes[i]) - rate * static_cast<double>(trials[i]);
    residuals += residual * residual;
  }
  const double m = static_cast<double>(clusters);
  const double variance = m / (m - 1.0) * residuals / (total_trials * total_trials);
  const double half_width = NormalQuantile975() * std::sqrt(variance);
  return {std::max(0.0, rate - half_width), std::min(1.0, rate + half_width)};
}

}  // namespace ecaso::sweep
