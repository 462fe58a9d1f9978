// The write cost a session store adds to a live step: one committed append (the step body and
// its answer) for K = 8 and 1,000 UAVs, with synchronous=FULL (second argument 1: an fsync per
// commit, the default) and NORMAL (0). The UAVs are on a ring `spacing` m apart bound for the
// antipode: at 6 m the answer lists about 25 pairs per UAV (the worst case for its size), at
// 60 m about 2 (its neighbours). The body and the
// answer are real ones: the first step of K UAVs on a ring, through live::Session. The store is
// made in the working directory, so that the fsync is the disk's (a tmpfs /tmp would hide it).
#include "live_session.h"
#include "session_store.h"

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
  std::string answer;
};

StepTexts RingStep(int count, double spacing) {
  ecaso::live::SessionSpec spec;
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
  const std::string body = ecaso::json::Dump(ecaso::live::FixLogStep(0, spec.uavs, fixes));
  const ecaso::live::StepAnswer answer = session.Step(nlohmann::json::parse(body));
  return {body, ecaso::json::Dump(answer.document)};
}

void BM_SessionStoreAppendStep(benchmark::State& state) {
  const int count = static_cast<int>(state.range(0));
  const StepTexts step = RingStep(count, static_cast<double>(state.range(2)));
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
      if (!store->AppendStep("bench", step.body, step.answer, error)) {
        state.SkipWithError(error.c_str());
        break;
      }
  }
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((path + suffix).c_str());
  state.counters["bytes"] = static_cast<double>(step.body.size() + step.answer.size());
  state.counters["pairs"] = static_cast<double>(nlohmann::json::parse(step.answer)["pairs"].size());
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(step.body.size() + step.answer.size()));
}

BENCHMARK(BM_SessionStoreAppendStep)
    ->ArgsProduct({{8, 1000}, {1, 0}, {6, 60}})
    ->ArgNames({"uavs", "full_sync", "spacing"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
