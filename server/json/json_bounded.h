// The one entry point for JSON text from outside: every CLI file, HTTP body, sweep spec and
// session body goes through ParseJsonBounded, so no input can nest deep enough to overflow the
// stack of nlohmann's recursive dump and comparisons, and no number literal escapes as an
// exception. Messages quote input through Excerpt, never through an unbounded dump.
#pragma once

#include "ecaso/validation.h"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ecaso::json {

/// Deepest nesting of arrays and objects accepted. Scenarios need 3; 64 leaves room for any
/// document a person writes, and keeps recursion in the library far from the stack limit.
inline constexpr int kMaxJsonDepth = 64;

/// Longest quote of client input inside an error message, characters (before "...").
inline constexpr std::size_t kMaxQuoteChars = 60;

enum class JsonFailure {
  kNone,
  kMalformed,       ///< not JSON grammar (HTTP 400)
  kTooDeep,         ///< grammar fine, nesting beyond the limit (HTTP 422)
  kNumberOverflow,  ///< grammar fine, a number literal beyond double range such as 1e400 (HTTP 422)
};
const char* AsString(JsonFailure failure);

struct JsonParse {
  std::optional<nlohmann::json> document;  ///< set only when failure is kNone
  JsonFailure failure = JsonFailure::kNone;
  /// One error: path of the field where the parser stopped ("" for the document), and a message
  /// naming that path or the byte offset.
  std::vector<FieldError> errors;
};

/// Parses `text` with nesting capped at `max_depth`. Never throws for any input.
JsonParse ParseJsonBounded(std::string_view text, int max_depth = kMaxJsonDepth);

/// At most `max_chars` characters of the value's JSON text (then "..."), valid UTF-8, cut before
/// the whole value is serialised: safe for any document, however large or deep.
std::string Excerpt(const nlohmann::json& value, std::size_t max_chars = kMaxQuoteChars);

/// The same for raw client text (a key, a header), with control characters escaped.
std::string Excerpt(std::string_view text, std::size_t max_chars = kMaxQuoteChars);

/// The paths ("path.key", or "key" at the top) of the keys of `object` that are not in
/// `allowed`, each key quoted through Excerpt: unknown keys are errors, so a typo never passes
/// silently, and a hostile key is named in a line.
std::vector<std::string> UnknownKeyPaths(const nlohmann::json& object, const std::string& path,
                                         std::initializer_list<const char*> allowed);

}  // namespace ecaso::json
