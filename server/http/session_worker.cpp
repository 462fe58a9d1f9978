#include "session_worker.h"

#include "json_bounded.h"
#include "step_record.h"

namespace ecaso::worker {
namespace {

constexpr const char* kJson = "application/json";

MissionOutcome Refused(std::string why) {
  MissionOutcome outcome;
  outcome.error = std::move(why);
  return outcome;
}

MissionOutcome Answered(const std::string& session_outcome, std::string body) {
  MissionOutcome outcome;
  outcome.ok = true;
  outcome.session_outcome = session_outcome;
  outcome.content_type = kJson;
  outcome.body = std::move(body);
  return outcome;
}

}  // namespace

MissionOutcome AnswerSessionCall(const MissionJob& job, std::unique_ptr<live::Session>& session) {
  // The service parsed and checked every body already; the bounded reader keeps this side as
  // safe as that one should the two ever disagree.
  const json::JsonParse body = json::ParseJsonBounded(job.scenario_text);
  if (!body.document) return Refused("the worker could not re-read a session body the service had accepted");
  if (job.session_call == session_call::kCreate) {
    if (session) return Refused("create sent to a worker that holds a session already");
    live::SessionSpecParse parsed = live::ParseSessionSpec(*body.document, job.session_max_uavs);
    if (!parsed.spec) return Refused("the worker could not re-read a session the service had accepted");
    session = std::make_unique<live::Session>(job.session_id, *parsed.spec, job.session_max_uavs);
    return Answered(session_call::kState, json::Dump(session->State()));
  }
  if (!session) return Refused("a session call before create");
  if (job.session_call == session_call::kState) return Answered(session_call::kState, json::Dump(session->State()));
  if (job.session_call == session_call::kStep) {
    std::optional<RecordedStep> recorded;
    if (!job.session_record.empty() && !(recorded = live::DecodeStepRecord(job.session_record)))
      return Refused("the worker could not read a stored step record");
    live::StepAnswer answer = session->Step(*body.document, recorded ? &*recorded : nullptr);
    // Compact: a step's answer is the one large document of a session, sent every tau.
    MissionOutcome outcome = Answered(live::AsString(answer.outcome), live::JsonLine(answer.document));
    outcome.session_errors = std::move(answer.errors);
    outcome.session_next_step = answer.next_step;
    if (answer.outcome == live::StepOutcome::kAnswered) outcome.session_record = live::EncodeStepRecord(session->last_record());
    return outcome;
  }
  if (job.session_call == session_call::kPatch) {
    live::PatchAnswer answer = session->Patch(*body.document);
    MissionOutcome outcome = Answered(session_call::kPatch, json::Dump(session->State()));
    outcome.session_errors = std::move(answer.errors);
    return outcome;
  }
  return Refused("unknown session call");
}

}  // namespace ecaso::worker
