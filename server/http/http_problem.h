// RFC 9457 problem documents: every error the service returns is one of these, naming each bad
// field in `errors`, so a client can fix all of them in one go.
#pragma once

#include "ecaso/validation.h"

#include <httplib.h>

#include <string>
#include <string_view>
#include <vector>

namespace ecaso::http {

inline constexpr const char* kProblemContentType = "application/problem+json";

/// The problem `type` URI and `title` for a status code this service uses.
struct ProblemKind {
  const char* type;
  const char* title;
};
ProblemKind ProblemKindFor(int status);

/// 503 and 504 reasons a client may want to tell apart (the default 503 kind is queue-full).
inline constexpr ProblemKind kWorkerLostProblem = {"urn:ecaso:problem:worker-lost", "Mission worker lost"};
inline constexpr ProblemKind kSessionDeadlineProblem = {"urn:ecaso:problem:session-deadline",
                                                        "Session call deadline exceeded"};
inline constexpr ProblemKind kMemoryLimitProblem = {"urn:ecaso:problem:memory-limit", "Worker memory limit"};
inline constexpr ProblemKind kShuttingDownProblem = {"urn:ecaso:problem:shutting-down", "Service shutting down"};
/// Logged, never received: the client closed its connection before its mission was flown.
inline constexpr ProblemKind kClientClosedProblem = {"urn:ecaso:problem:client-closed", "Client closed the request"};
inline constexpr int kClientClosedStatus = 499;
/// 503: the results held for clients still reading them reached --max-held-responses.
inline constexpr ProblemKind kResultsUnreadProblem = {"urn:ecaso:problem:results-unread",
                                                      "Too many results still being read"};
/// 409: the last step resent with a body other than the one it was answered for.
inline constexpr ProblemKind kStepAlreadyAnsweredProblem = {"urn:ecaso:problem:step-already-answered",
                                                            "Step already answered"};
/// 503: the session store did not commit a call, which was therefore not applied.
inline constexpr ProblemKind kSessionStoreProblem = {"urn:ecaso:problem:session-store", "Session store write failed"};
inline constexpr ProblemKind kTooManyConnectionsProblem = {"urn:ecaso:problem:too-many-connections",
                                                           "Too many connections"};

/// The problem document's text: type, title, status, detail, errors.
std::string ProblemJson(int status, std::string_view detail, const std::vector<FieldError>& errors);
std::string ProblemJson(const ProblemKind& kind, int status, std::string_view detail,
                        const std::vector<FieldError>& errors);

/// Sets status, body and content type of `response`.
void WriteProblem(httplib::Response& response, int status, std::string_view detail,
                  const std::vector<FieldError>& errors = {});
void WriteProblem(httplib::Response& response, const ProblemKind& kind, int status, std::string_view detail,
                  const std::vector<FieldError>& errors = {});

}  // namespace ecaso::http
