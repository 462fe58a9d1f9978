// The worker side of live sessions: one `ecaso worker` process holds one live::Session for its
// whole life and answers the service's calls on it (MissionJob::session_call). A session's
// solvers then live outside the server process, as a mission's do, so no two sessions' solver
// objects ever meet in one process, and a step that overruns its time or memory is killed with
// its process while the service stays well.
#pragma once

#include "live_session.h"
#include "mission_worker_protocol.h"

#include <cstddef>
#include <memory>

namespace ecaso::worker {

/// Answers one call on `session` (empty until "create"). Never throws for a malformed call: it
/// answers !ok with the reason.
MissionOutcome AnswerSessionCall(const MissionJob& job, std::unique_ptr<live::Session>& session);

/// Readies this process's heap for the steps of a session of `uav_count` UAVs: freed memory is
/// kept for the next step, and memory in proportion to the fleet is touched once now, so that no
/// step pays the first touch of its pages. AnswerSessionCall calls it at create and after a
/// patch; it does nothing when the heap is ready for as many UAVs already. Answers never depend
/// on it: it moves no data, only when pages are first mapped.
void PrepareSessionHeap(std::size_t uav_count);

}  // namespace ecaso::worker
