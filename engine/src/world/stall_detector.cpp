#include "ecaso/stall_detector.h"

#include "world/progress_threshold.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ecaso {

StallDetector::StallDetector(std::size_t uavs, bool three_d)
    : marks_(uavs, std::numeric_limits<double>::infinity()), three_d_(three_d) {}

void StallDetector::Join() { marks_.push_back(std::numeric_limits<double>::infinity()); }

void StallDetector::Leave(int slot) { marks_.erase(marks_.begin() + slot); }

void StallDetector::Unmark(int slot) { marks_[static_cast<std::size_t>(slot)] = std::numeric_limits<double>::infinity(); }

bool StallDetector::Progressed(const StepReport& report, const std::vector<ControlledUav>& uavs) {
  bool progressed = false;
  for (const UavCommand& command : report.commands) {
    double& mark = marks_[static_cast<std::size_t>(command.slot)];
    const UavSpec& spec = uavs[static_cast<std::size_t>(command.slot)].spec;
    double distance = (command.estimate - spec.target).norm();
    double threshold = internal::ProgressThreshold(command.covariance);
    if (three_d_) {
      // A climb is progress too; the altitude's sigma joins the floor.
      distance = std::hypot(distance, command.estimate_z - spec.target_z);
      threshold = std::max(threshold, 3.0 * std::sqrt(command.variance_z));
    }
    if (command.arrived || distance < mark - threshold) {
      mark = distance;
      progressed = true;
    }
  }
  return progressed;
}

}  // namespace ecaso
