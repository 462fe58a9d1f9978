#include "json_body.h"

#include "json_bounded.h"

namespace ecaso::http {

JsonBody ParseJsonBody(const std::string& text) {
  JsonBody out;
  json::JsonParse parsed = json::ParseJsonBounded(text);
  out.document = std::move(parsed.document);
  if (!out.document) out.status = parsed.failure == json::JsonFailure::kMalformed ? 400 : 422;
  out.errors = std::move(parsed.errors);
  return out;
}

}  // namespace ecaso::http
