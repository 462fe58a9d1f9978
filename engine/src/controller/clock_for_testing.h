// Tests only: a step's solve that finds the clock already run out, so that a test can cut a
// chosen solve without a timing race.
#pragma once

namespace ecaso::internal {

/// The solve of each step planned with no time left: 0 its first plan, k its k-th budget
/// re-plan (StepBudget::replans); -1, the default, leaves it to the clock. Per thread; a
/// replayed step ignores it.
inline thread_local int clock_out_at_solve = -1;

}  // namespace ecaso::internal
