// The write cost a session store adds to a live step: one committed append for K = 8 and 1,000
// UAVs, with synchronous=FULL (second argument 1: an fsync per commit) and NORMAL (0, the
// service's default). The UAVs are on a ring `spacing` m apart bound for the antipode: at 6 m
// about 25 pairs per UAV are in the plan, at 60 m about 2 (its neighbours). What is appended
// (`stored`): 0 the step body and its record, as the store keeps a step; 1 the same for a step
// its deadline (1 ms) cut, whose record holds the commands it answered; 2 the step body and its
// whole answer with every pair listed, what a store that kept each answer wrote. The texts are
// real ones: the first step of K UAVs on a ring, through live::Session. The store is made in the
// working directory, so that the fsync is the disk's (a tmpfs /tmp would hide it).
#include "live_session.h"
#include "session_store.h"
#include "step_record.h"

#include "json_codec.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace {

struct StepTexts {
  std::string body;
  std::string stored;  // what is appended beside the body
};

StepTexts RingStep(int count, double spacing, int stored) {
  ecaso::live::SessionSpec spec;
  spec.all_pairs = true;
  if (stored == 1) spec.settings.step_deadline = 0.001;
  const double radius = std::max(2.0 * spacing, spacing * count / (2.0 * M_PI));
  std::vector<std::optional<ecaso::Vec2>> fixes;
  for (int k = 0; k < count; ++k) {
    const double angle = 2.0 * M_PI * k / count;
    const ecaso::Vec2 position = radius * ecaso::Vec2(std::cos(angle), std::sin(angle));
    ecaso::UavSpec u;
    u.id = "U" + std::to_string(k);
    u.target = -position;
    spec.uavs.push_back(u);
    fixes.emplace_back(position);
  }
  ecaso::live::Session session("bench", spec, count);
  const std::string body = ecaso::live::JsonLine(ecaso::live::FixLogStep(0, spec.uavs, fixes));  // as a client sends it
  const ecaso::live::StepAnswer answer = session.Step(nlohmann::json::parse(body));
  return {body, stored == 2 ? ecaso::json::Dump(answer.document) : ecaso::live::EncodeStepRecord(session.last_record())};
}

void BM_SessionStoreAppendStep(benchmark::State& state) {
  const int count = static_cast<int>(state.range(0));
  const StepTexts step = RingStep(count, static_cast<double>(state.range(2)), static_cast<int>(state.range(3)));
  const std::string path = "ecaso_session_store_bench.db";
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((path + suffix).c_str());
  std::string error;
  {
    std::unique_ptr<ecaso::http::SessionStore> store = ecaso::http::SessionStore::Open(path, state.range(1) != 0, error);
    if (!store || !store->Create("bench", "{}", count, error)) {
      state.SkipWithError(error.c_str());
      return;
    }
    for (auto _ : state)
      if (!store->AppendStep("bench", step.body, step.stored, error)) {
        state.SkipWithError(error.c_str());
        break;
      }
  }
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((path + suffix).c_str());
  state.counters["bytes"] = static_cast<double>(step.body.size() + step.stored.size());
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(step.body.size() + step.stored.size()));
}

BENCHMARK(BM_SessionStoreAppendStep)
    ->ArgsProduct({{8, 1000}, {1, 0}, {6, 60}, {0, 1, 2}})
    ->ArgNames({"uavs", "full_sync", "spacing", "stored"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
