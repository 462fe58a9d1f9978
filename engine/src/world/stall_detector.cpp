#include "ecaso/stall_detector.h"

#include "world/progress_threshold.h"

#include <limits>

namespace ecaso {

StallDetector::StallDetector(std::size_t uavs) : marks_(uavs, std::numeric_limits<double>::infinity()) {}

void StallDetector::Join() { marks_.push_back(std::numeric_limits<double>::infinity()); }

void StallDetector::Leave(int slot) { marks_.erase(marks_.begin() + slot); }

void StallDetector::Unmark(int slot) { marks_[static_cast<std::size_t>(slot)] = std::numeric_limits<double>::infinity(); }

bool StallDetector::Progressed(const StepReport& report, const std::vector<ControlledUav>& uavs) {
  bool progressed = false;
  for (const UavCommand& command : report.commands) {
    double& mark = marks_[static_cast<std::size_t>(command.slot)];
    const double distance = (command.estimate - uavs[static_cast<std::size_t>(command.slot)].spec.target).norm();
    if (command.arrived || distance < mark - internal::ProgressThreshold(command.covariance)) {
      mark = distance;
      progressed = true;
    }
  }
  return progressed;
}

}  // namespace ecaso
