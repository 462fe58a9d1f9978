// Statistics of a sweep: per-point summaries of run metrics and binomial intervals for the
// calibration's collision frequencies.
#pragma once

#include <cstdint>
#include <vector>

namespace ecaso::sweep {

struct Interval {
  double low = 0.0;
  double high = 0.0;
};

struct SampleSummary {
  int n = 0;
  double mean = 0.0;
  double sd = 0.0;  ///< sample standard deviation (n - 1); 0 for n < 2
  Interval ci95;    ///< Student-t interval of the mean; collapses to the mean for n < 2
};

SampleSummary Summarise(const std::vector<double>& values);

/// Wilson score interval of a binomial proportion at 95 %: well behaved at 0 and at small n,
/// unlike the normal approximation.
Interval WilsonInterval95(std::int64_t successes, std::int64_t trials);

/// 95 % interval of a pooled rate sum(c_i) / sum(n_i) over clusters (missions) whose trials are
/// correlated within a cluster: the ratio estimator's cluster-robust variance. Honest where the
/// pair-steps of one mission share a filter error, which the binomial interval ignores.
Interval ClusterRobustInterval95(const std::vector<std::int64_t>& successes, const std::vector<std::int64_t>& trials);

}  // namespace ecaso::sweep
