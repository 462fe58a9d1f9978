#include "http_problem.h"

#include "json_codec.h"

namespace ecaso::http {

ProblemKind ProblemKindFor(int status) {
  switch (status) {
    case 400: return {"urn:ecaso:problem:malformed-request", "Malformed request"};
    case 404: return {"urn:ecaso:problem:not-found", "Not found"};
    case 405: return {"urn:ecaso:problem:method-not-allowed", "Method not allowed"};
    case 406: return {"urn:ecaso:problem:not-acceptable", "Not acceptable"};
    case 408: return {"urn:ecaso:problem:request-timeout", "Request timeout"};
    case 413: return {"urn:ecaso:problem:payload-too-large", "Payload too large"};
    case 414: return {"urn:ecaso:problem:uri-too-long", "URI too long"};
    case 415: return {"urn:ecaso:problem:unsupported-media-type", "Unsupported media type"};
    case 409: return {"urn:ecaso:problem:conflict", "Conflict"};
    case 422: return {"urn:ecaso:problem:invalid-input", "Invalid input"};
    case 429: return {"urn:ecaso:problem:too-many-sessions", "Too many sessions"};
    case 503: return {"urn:ecaso:problem:queue-full", "Service busy"};
    case 504: return {"urn:ecaso:problem:mission-deadline", "Mission deadline exceeded"};
    default: break;
  }
  if (status >= 400 && status < 500) return {"urn:ecaso:problem:client-error", "Client error"};
  return {"urn:ecaso:problem:internal-error", "Internal error"};
}

std::string ProblemJson(int status, std::string_view detail, const std::vector<FieldError>& errors) {
  return ProblemJson(ProblemKindFor(status), status, detail, errors);
}

std::string ProblemJson(const ProblemKind& kind, int status, std::string_view detail,
                        const std::vector<FieldError>& errors) {
  json::Document document;
  document["type"] = kind.type;
  document["title"] = kind.title;
  document["status"] = status;
  document["detail"] = std::string(detail);
  json::Document list = json::Document::array();
  for (const auto& error : errors) list.push_back({{"path", error.path}, {"message", error.message}});
  document["errors"] = std::move(list);
  // Laid out like every other document the service writes (json::Dump), but client text can
  // hold invalid UTF-8, and replacing it keeps the problem document valid JSON instead of throwing.
  return document.dump(2, ' ', false, json::Document::error_handler_t::replace) + "\n";
}

void WriteProblem(httplib::Response& response, int status, std::string_view detail,
                  const std::vector<FieldError>& errors) {
  response.status = status;
  response.set_content(ProblemJson(status, detail, errors), kProblemContentType);
}

void WriteProblem(httplib::Response& response, const ProblemKind& kind, int status, std::string_view detail,
                  const std::vector<FieldError>& errors) {
  response.status = status;
  response.set_content(ProblemJson(kind, status, detail, errors), kProblemContentType);
}

}  // namespace ecaso::http
