#include "controller/fix_monitor.h"

#include <boost/math/distributions/chi_squared.hpp>

#include <Eigen/Dense>

#include <numeric>

namespace ecaso::internal {

double MonitorThreshold() {
  static const double threshold = boost::math::quantile(
      boost::math::complement(boost::math::chi_squared(2.0 * kMonitorWindow), kMonitorFalseAlarm));
  return threshold;
}

double Nis(const Eigen::Vector2d& innovation, const Eigen::Matrix2d& innovation_covariance) {
  return innovation.dot(innovation_covariance.ldlt().solve(innovation));
}

bool MonitorVerdict(std::vector<double>& window, double nis, bool flagged) {
  window.push_back(nis);
  if (window.size() > static_cast<std::size_t>(kMonitorWindow)) window.erase(window.begin());
  if (window.size() < static_cast<std::size_t>(kMonitorWindow)) return flagged;
  return std::accumulate(window.begin(), window.end(), 0.0) > MonitorThreshold();
}

}  // namespace ecaso::internal
