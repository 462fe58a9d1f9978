// The write cost a session store adds to a live step: one committed append (the step body and
// its answer, WAL with synchronous=FULL, so one fsync) for K = 8 and 1,000 UAVs. The body and the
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

StepTexts RingStep(int count) {
  ecaso::live::SessionSpec spec;
  const double radius = std::max(12.0, 6.0 * count / (2.0 * M_PI));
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
  const StepTexts step = RingStep(count);
  const std::string path = "ecaso_session_store_bench.db";
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((path + suffix).c_str());
  std::string error;
  {
    std::unique_ptr<ecaso::http::SessionStore> store = ecaso::http::SessionStore::Open(path, error);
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
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(step.body.size() + step.answer.size()));
}

BENCHMARK(BM_SessionStoreAppendStep)->Arg(8)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
