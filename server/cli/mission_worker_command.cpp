// `ecaso worker`: the hidden subcommand that `ecaso serve` runs in each mission worker process
// and in each live session's worker. It reads MissionJob frames on fd 3 and answers each with a
// MissionOutcome frame on fd 4 (see mission_worker_protocol.h), until fd 3 reaches end of file.
//
// SIGTERM asks the mission in flight to stop at the next step boundary (it is then answered
// with status "timeout" and what was flown); the parent sends it when its drain grace runs out.
#include "commands.h"
#include "ecaso/mission.h"
#include "ecaso/render/mission_animation.h"
#include "ecaso/render/mission_html.h"
#include "ecaso/render/mission_png.h"
#include "base64.h"
#include "mission_query.h"
#include "json_codec.h"
#include "mission_worker_protocol.h"
#include "session_worker.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>

namespace ecaso::cli {
namespace {

volatile sig_atomic_t g_stop_requested = 0;

void OnStopSignal(int) { g_stop_requested = 1; }

worker::MissionOutcome Fly(const worker::MissionJob& job) {
  worker::MissionOutcome outcome;
  const json::ScenarioParse parsed = json::ParseScenarioText(job.scenario_text);
  const std::multimap<std::string, std::string> params(job.query.begin(), job.query.end());
  const http::MissionQueryParse query = http::ParseMissionQuery(params);
  if (!parsed.scenario || !query.errors.empty()) {
    // The parent validated both already; reaching this means the two disagree. Past this point
    // the render options have passed ValidateRenderOptions (inside ParseMissionQuery).
    outcome.error = "the worker could not re-read a job the service had accepted";
    return outcome;
  }
  const Scenario& scenario = *parsed.scenario;
  render::RenderOptions render_options = query.query.render;
  render_options.geodetic = parsed.frame.has_value();
  MissionControl control;
  control.wall_time_limit = job.wall_time_limit_s;
  control.should_stop = [] { return g_stop_requested != 0; };
  // A picture needs the paths; JSON alone holds them only when output.trajectories asks.
  control.keep_trajectories = job.want_png || job.include_image || job.want_geojson || job.want_gif || job.want_html;
  const MissionResult result = RunMission(scenario, control);

  outcome.mission_status = AsString(result.status);
  outcome.solver_seconds = result.metrics.solver.total_ms * 1e-3;
  outcome.solves = result.metrics.solver.solves;
  outcome.failures = result.metrics.solver.failures;
  if (job.want_png) {
    const std::vector<unsigned char> png = render::RenderValidatedMissionPng(scenario, result, render_options);
    outcome.body.assign(png.begin(), png.end());
    outcome.content_type = "image/png";
  } else if (job.want_html) {
    outcome.body = render::RenderMissionHtml(scenario, result);
    outcome.content_type = "text/html; charset=utf-8";
  } else if (job.want_gif) {
    render::AnimationOptions animation = query.query.animation;
    animation.geodetic = parsed.frame.has_value();
    const std::vector<unsigned char> gif = render::RenderMissionGif(scenario, result, animation);
    outcome.body.assign(gif.begin(), gif.end());
    outcome.content_type = "image/gif";
  } else if (job.want_geojson && parsed.frame) {
    outcome.body = json::Dump(json::ResultToGeoJson(result, scenario, *parsed.frame));
    outcome.content_type = "application/geo+json";
  } else {
    json::Document document = json::ResultToJson(result, scenario, parsed.frame);
    if (job.include_image) {
      document["image_png_base64"] = http::Base64Encode(render::RenderValidatedMissionPng(scenario, result, render_options));
    }
    outcome.body = json::Dump(document);
    outcome.content_type = "application/json";
  }
  outcome.ok = true;
  return outcome;
}

int ServeJobs() {
  if (::fcntl(worker::kJobFd, F_GETFD) < 0 || ::fcntl(worker::kOutcomeFd, F_GETFD) < 0) {
    std::fprintf(stderr, "ecaso worker: started by ecaso serve only (it reads jobs on fd %d and answers on fd %d)\n",
                 worker::kJobFd, worker::kOutcomeFd);
    return 2;
  }
  // The parent's death must end the worker even in the middle of a step.
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  // The parent may have died before the line above took effect; then getppid() is no longer it.
  const char* spawner = std::getenv(worker::kWorkerEnvironmentVariable);
  if (spawner == nullptr || std::to_string(::getppid()) != spawner) return 1;
  struct sigaction stop {};
  stop.sa_handler = OnStopSignal;
  sigemptyset(&stop.sa_mask);
  ::sigaction(SIGTERM, &stop, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
  ::signal(SIGINT, SIG_IGN);  // the server owns Ctrl-C and drains its workers itself
  // The parent starts it with SIGTERM blocked, so a stop sent during start-up waits for the handler.
  sigset_t term;
  sigemptyset(&term);
  sigaddset(&term, SIGTERM);
  ::pthread_sigmask(SIG_UNBLOCK, &term, nullptr);

  std::unique_ptr<live::Session> session;  // a session worker's, from its create call on
  for (;;) {
    std::string head, payload;
    const worker::FrameStatus status = worker::ReadFrame(worker::kJobFd, head, payload);
    if (status == worker::FrameStatus::kEndOfFile) return 0;
    if (status != worker::FrameStatus::kOk) return 1;
    worker::MissionOutcome outcome;
    if (const auto job = worker::DecodeJob(head, std::move(payload))) {
      try {
        outcome = job->session_call.empty() ? Fly(*job) : worker::AnswerSessionCall(*job, session);
      } catch (const std::exception& e) {
        outcome = {};
        outcome.error = e.what();
      }
    } else {
      outcome.error = "malformed job frame";
    }
    const std::string frame = worker::EncodeOutcome(outcome);
    if (!worker::WriteAll(worker::kOutcomeFd, frame.data(), frame.size())) return 1;
  }
}

}  // namespace

void RegisterWorkerCommand(CLI::App& app, int& exit_code) {
  CLI::App* command = app.add_subcommand("worker", "Mission worker process of ecaso serve (internal)");
  command->group("");  // hidden from --help: only `ecaso serve` starts it
  command->callback([&exit_code] { exit_code = ServeJobs(); });
}

}  // namespace ecaso::cli
