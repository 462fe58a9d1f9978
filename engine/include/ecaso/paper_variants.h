// Which of the paper's printed (uncorrected) forms a planner setting uses. They exist only to
// reproduce the paper and are labelled as the paper's wherever they show: the result's
// planner.paper_variants, the CLI summary, the picture's caption and the mission's metrics all
// ask this one function.
#pragma once

#include "ecaso/scenario.h"

namespace ecaso {

struct PaperVariants {
  /// miqp with separation paper-l1: the L1 relaxation (19)-(29), which does not guarantee the
  /// separation (errata section 4). Other methods ignore `separation`, so it is no variant there.
  bool l1_separation = false;
  /// chance_formula paper-q2: the printed second-order Marcum Q, which under-estimates the risk.
  bool q2_formula = false;

  bool any() const { return l1_separation || q2_formula; }
};

PaperVariants PaperVariantsOf(const PlannerSettings& planner);

}  // namespace ecaso
