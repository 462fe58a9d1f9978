#include "session_worker.h"

#include "json_bounded.h"
#include "step_record.h"

#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <unistd.h>

#include <cstdlib>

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

// The heap a session's steps first touch, about: 2 to 3 pages (of 4 KiB) per UAV in the first
// step of random-K (K = 100 to 1,000), 4 to 5 in the first 20 steps; at most 12.25 MiB at 1,024 UAVs.
constexpr std::size_t kHeapBase = std::size_t{256} << 10;
constexpr std::size_t kHeapPerUav = std::size_t{12} << 10;

// The fleet size the heap was last prepared for: a patch that grows the fleet tops it up.
std::size_t g_prepared_uavs = 0;

}  // namespace

void PrepareSessionHeap(std::size_t uav_count) {
#ifdef __GLIBC__
  if (uav_count <= g_prepared_uavs) return;
  // A step's memory stays in the heap when freed, so the next step reuses its pages: without
  // this, glibc maps each large block afresh and returns it at free, and every first touch of a
  // page is a fault (about 10 us in a virtual machine).
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 64 << 20);
  const std::size_t bytes = kHeapBase + kHeapPerUav * uav_count;
  const auto page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  if (volatile char* block = static_cast<char*>(std::malloc(bytes))) {
    for (std::size_t k = 0; k < bytes; k += page) block[k] = 0;
    std::free(const_cast<char*>(block));
  }
  g_prepared_uavs = uav_count;
#else
  (void)uav_count;
#endif
}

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
    // The first step's one-off cost, the first touch of its working memory, paid here instead.
    PrepareSessionHeap(parsed.spec->uavs.size());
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
    PrepareSessionHeap(static_cast<std::size_t>(session->uav_count()));
    MissionOutcome outcome = Answered(session_call::kPatch, json::Dump(session->State()));
    outcome.session_errors = std::move(answer.errors);
    return outcome;
  }
  return Refused("unknown session call");
}

}  // namespace ecaso::worker
