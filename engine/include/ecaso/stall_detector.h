// The stall detector behind a mission's `deadlock` status (docs/method.md, "Stall detection"),
// shared by the simulated world and live sessions so that both call the same steps stalled.
#pragma once

#include "ecaso/controller.h"

#include <cstddef>
#include <vector>

namespace ecaso {

class StallDetector {
 public:
  /// `three_d`: distances and the threshold's sigma are 3D (UavCommand's altitude estimate).
  explicit StallDetector(std::size_t uavs = 0, bool three_d = false);

  void Join();            ///< a new slot at the end, not yet marked
  void Leave(int slot);   ///< later slots move down by one
  void Unmark(int slot);  ///< a new target: the UAV's next command counts as progress

  /// Whether a UAV of the step arrived, or got closer to its own target (by its estimate) than
  /// its last mark by more than max(0.5 m, 3 sigma of the estimate); moves those UAVs' marks.
  bool Progressed(const StepReport& report, const std::vector<ControlledUav>& uavs);

 private:
  std::vector<double> marks_;  // per slot: the estimated distance to its target at its last progress, m
  bool three_d_ = false;
};

}  // namespace ecaso
