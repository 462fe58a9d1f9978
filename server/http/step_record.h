// A step's record in the session store: the wall clock's facts of a step (ecaso::RecordedStep),
// which its body does not determine, as compact JSON. Doubles are written so that they read
// back to the same bits (the shortest text that round-trips; "nan", "inf" and "-inf" as strings).
#pragma once

#include "ecaso/controller.h"

#include <optional>
#include <string>

namespace ecaso::live {

std::string EncodeStepRecord(const RecordedStep& record);
/// nullopt for text that is not a record.
std::optional<RecordedStep> DecodeStepRecord(const std::string& text);

}  // namespace ecaso::live
