// The fix monitor (docs/method.md, "Fix monitor"): a UAV that does not fly its commands (wind, a
// fault, a lost link) shows in its fixes before anywhere else. Each fix's normalised innovation
// squared against the filter's prediction, NIS = nu^T S^-1 nu with nu = z - H x- and
// S = H P- H^T + R, is chi-square with 2 degrees of freedom while the model holds, and the sum of
// the last n (independent, as the innovations of a consistent filter are) is chi-square(2n). A UAV
// whose window sum exceeds its 1 - alpha quantile is flagged; it passes again when the sum of a
// full window is back under it.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace ecaso::internal {

/// Fixes per window: few enough that a drift is seen within a few steps, enough that one bad fix
/// (a GPS outlier) does not flag alone.
inline constexpr int kMonitorWindow = 5;
/// False-alarm rate per test (one test a UAV and fix, once the window is full) on a UAV that
/// flies its commands.
inline constexpr double kMonitorFalseAlarm = 1e-3;

/// The chi-square(2 kMonitorWindow) quantile at 1 - kMonitorFalseAlarm (Boost.Math).
double MonitorThreshold();

/// nu^T S^-1 nu.
double Nis(const Eigen::Vector2d& innovation, const Eigen::Matrix2d& innovation_covariance);

/// Appends `nis` to `window` (keeping the last kMonitorWindow) and returns the verdict: flagged
/// when a full window's sum exceeds the threshold, else not; `flagged` unchanged while the window
/// is not yet full.
bool MonitorVerdict(std::vector<double>& window, double nis, bool flagged);

}  // namespace ecaso::internal
