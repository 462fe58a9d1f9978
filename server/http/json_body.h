// A request body read as JSON through the bounded parser, with the HTTP status of a failure.
#pragma once

#include "ecaso/validation.h"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace ecaso::http {

/// A request body read as JSON. Syntax errors are 400; numbers that overflow a double
/// (e.g. 1e999) are valid JSON grammar but not representable, so they are 422 naming the field.
struct JsonBody {
  std::optional<nlohmann::json> document;
  int status = 0;  ///< 400 or 422 when `document` is empty
  std::vector<FieldError> errors;
};
JsonBody ParseJsonBody(const std::string& text);

}  // namespace ecaso::http
