// The session store on its own: what is appended comes back in order after the store is closed
// and opened again, a removed session is gone, and one process at a time owns a store file.
#include "json_bounded.h"
#include "live_session.h"
#include "session_store.h"
#include "step_record.h"

#include <gtest/gtest.h>

#include <sqlite3.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

namespace ecaso::http {
namespace {

class SessionStoreTest : public testing::Test {
 protected:
  void SetUp() override {
    path_ = testing::TempDir() + "/session_store_test_" +
            testing::UnitTest::GetInstance()->current_test_info()->name() + ".db";
    Clean();
  }
  void TearDown() override { Clean(); }
  void Clean() {
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) std::remove((path_ + suffix).c_str());
  }
  // One integer the store's file holds, read with SQLite directly (the store closed first).
  int QueryInt(const char* sql) const {
    sqlite3* db = nullptr;
    EXPECT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    sqlite3_stmt* statement = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &statement, nullptr), SQLITE_OK);
    EXPECT_EQ(sqlite3_step(statement), SQLITE_ROW);
    const int value = sqlite3_column_int(statement, 0);
    sqlite3_finalize(statement);
    sqlite3_close(db);
    return value;
  }
  std::string path_;
};

TEST_F(SessionStoreTest, AnAppendedLogComesBackInOrderAfterAReopen) {
  std::string error;
  {
    auto store = SessionStore::Open(path_, true, error);
    ASSERT_TRUE(store) << error;
    ASSERT_TRUE(store->Create("s1", R"({"uavs": []})", 16, error)) << error;
    ASSERT_TRUE(store->Create("s2", "{}", 8, error)) << error;
    ASSERT_TRUE(store->AppendStep("s1", R"({"step": 0})", "record 0", error)) << error;
    ASSERT_TRUE(store->AppendPatch("s1", R"({"leave": ["A"]})", error)) << error;
    // Bytes are kept as they are, NUL included.
    ASSERT_TRUE(store->AppendStep("s1", std::string("{\"step\": 1}\0x", 13), "record 1", error)) << error;
    EXPECT_FALSE(store->AppendStep("nobody", "{}", "x", error)) << "a step of an unknown session";
  }
  auto store = SessionStore::Open(path_, true, error);
  ASSERT_TRUE(store) << error;
  const auto heads = store->Sessions(error);
  ASSERT_EQ(heads.size(), 2u);
  EXPECT_EQ(heads[0].id, "s1");
  EXPECT_EQ(heads[1].id, "s2");
  const auto s1 = store->Load("s1", error);
  ASSERT_TRUE(s1) << error;
  EXPECT_EQ(s1->create_body, R"({"uavs": []})");
  EXPECT_EQ(s1->max_uavs, 16);
  ASSERT_EQ(s1->events.size(), 3u);
  EXPECT_EQ(s1->events[0].kind, StoredEventKind::kStep);
  EXPECT_EQ(s1->events[0].body, R"({"step": 0})");
  EXPECT_EQ(s1->events[0].record.value_or(""), "record 0");
  EXPECT_EQ(s1->events[1].kind, StoredEventKind::kPatch);
  EXPECT_EQ(s1->events[1].body, R"({"leave": ["A"]})");
  EXPECT_FALSE(s1->events[1].record);
  EXPECT_EQ(s1->events[2].body, std::string("{\"step\": 1}\0x", 13));
  EXPECT_EQ(s1->events[2].record.value_or(""), "record 1");
  // The answer is regenerated from the records, never stored.
  EXPECT_FALSE(s1->last_answer);
  EXPECT_FALSE(store->LastAnswer("s1", error));
  const auto s2 = store->Load("s2", error);
  ASSERT_TRUE(s2) << error;
  EXPECT_TRUE(s2->events.empty());
  EXPECT_FALSE(s2->last_answer);

  // A removed session takes its events with it.
  ASSERT_TRUE(store->Remove("s1", error)) << error;
  EXPECT_FALSE(store->Load("s1", error));
  store.reset();
  EXPECT_EQ(QueryInt("SELECT COUNT(*) FROM events"), 0);
}

// A store of schema 1 (each step's body and the last answer, no records) opens as schema 2:
// its sessions keep their events, read without records, and their last answer until a step
// with a record follows.
TEST_F(SessionStoreTest, ASchemaOneStoreIsUpgradedInPlace) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db,
                         "CREATE TABLE sessions (id TEXT PRIMARY KEY, create_body BLOB NOT NULL, max_uavs INTEGER NOT NULL, "
                         "  events INTEGER NOT NULL DEFAULT 0, last_answer BLOB, last_used REAL NOT NULL);"
                         "CREATE TABLE events (session TEXT NOT NULL, seq INTEGER NOT NULL, kind INTEGER NOT NULL, "
                         "  body BLOB NOT NULL, PRIMARY KEY (session, seq));"
                         // Text as the store binds it: blobs.
                         "INSERT INTO sessions VALUES (CAST('old' AS BLOB), CAST('{}' AS BLOB), 8, 1, CAST('the answer' AS BLOB), 0);"
                         "INSERT INTO events VALUES (CAST('old' AS BLOB), 0, 1, CAST('{\"step\": 0}' AS BLOB));"
                         "PRAGMA user_version=1;",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  std::string error;
  auto store = SessionStore::Open(path_, false, error);
  ASSERT_TRUE(store) << error;
  auto old = store->Load("old", error);
  ASSERT_TRUE(old) << error;
  ASSERT_EQ(old->events.size(), 1u);
  EXPECT_EQ(old->events[0].body, R"({"step": 0})");
  EXPECT_FALSE(old->events[0].record);
  EXPECT_EQ(old->last_answer.value_or(""), "the answer");
  EXPECT_EQ(store->LastAnswer("old", error).value_or(""), "the answer");
  ASSERT_TRUE(store->AppendStep("old", R"({"step": 1})", "record 1", error)) << error;
  EXPECT_FALSE(store->LastAnswer("old", error));
  old = store->Load("old", error);
  ASSERT_TRUE(old) << error;
  ASSERT_EQ(old->events.size(), 2u);
  EXPECT_EQ(old->events[1].record.value_or(""), "record 1");
  store.reset();
  EXPECT_EQ(QueryInt("PRAGMA user_version"), 2);
}

TEST_F(SessionStoreTest, OneOwnerAtATime) {
  std::string error;
  auto first = SessionStore::Open(path_, true, error);
  ASSERT_TRUE(first) << error;
  auto second = SessionStore::Open(path_, true, error);
  EXPECT_FALSE(second);
  EXPECT_NE(error.find("is in use by another process"), std::string::npos) << error;
  first.reset();
  EXPECT_TRUE(SessionStore::Open(path_, true, error)) << error;
}

TEST_F(SessionStoreTest, AFileThatIsNotAStoreIsNamed) {
  std::ofstream(path_) << "not a database, but long enough to be read as one's header ...........................";
  std::string error;
  EXPECT_FALSE(SessionStore::Open(path_, true, error));
  EXPECT_NE(error.find(path_), std::string::npos) << error;
  EXPECT_FALSE(SessionStore::Open(testing::TempDir() + "/no/such/dir/s.db", true, error));
  EXPECT_NE(error.find("no/such/dir"), std::string::npos) << error;
}

// A geodetic session with a zone, its create, steps and zone patches logged as the service logs
// them; rebuilt from the reopened store by replaying the log (each step with its record), it
// gives every answer again byte for byte, wall-clock solve_ms included, and answers on as the
// session that was never interrupted.
TEST_F(SessionStoreTest, AGeodeticSessionWithZonesIsRebuiltFromItsLog) {
  const std::string create = R"({"frame": {"origin": [2.35, 48.85]}, "planner": {"method": "qp"},
      "uavs": [{"id": "A", "target": [2.3511, 48.85], "sigma": 0.3}, {"id": "B", "target": [2.35, 48.8503], "sigma": 0.3}],
      "zones": {"features": [{"identifier": "Z1", "name": "school", "geometry": [{"uomDimensions": "M",
        "horizontalProjection": {"type": "Circle", "center": [2.3502, 48.8502], "radius": 4}}]}]}})";
  const auto step = [](int k) {
    const double east = 1.3e-4 * k;  // about 9.5 m a step
    return "{\"step\": " + std::to_string(k) + ", \"fixes\": [{\"id\": \"A\", \"position\": [" + std::to_string(2.35 + east) +
           ", 48.85]}, {\"id\": \"B\", \"position\": [2.3506, " + std::to_string(48.85 + 0.3 * east) + "]}]}";
  };
  const std::string add_zone = R"({"zones": {"add": {"type": "FeatureCollection", "features": [{"type": "Feature",
      "properties": {"name": "tfr", "radius": 5}, "geometry": {"type": "Point", "coordinates": [2.35026, 48.85]}}]}}})";
  const std::string remove_zone = R"({"zones": {"remove": ["school"]}})";
  const auto parse = [](const std::string& text) { return json::ParseJsonBounded(text).document.value(); };
  const auto text = [](json::Document answer) {
    answer["solver"].erase("solve_ms");
    return json::Dump(answer);
  };
  const auto open = [&] {
    const live::SessionSpecParse spec = live::ParseSessionSpec(parse(create), 16);
    EXPECT_TRUE(spec.spec) << (spec.errors.empty() ? "" : spec.errors[0].message);
    return std::make_unique<live::Session>("g1", spec.spec.value(), 16);
  };

  std::string error;
  auto uninterrupted = open();
  std::vector<json::Document> answers;
  {
    auto store = SessionStore::Open(path_, true, error);
    ASSERT_TRUE(store) << error;
    ASSERT_TRUE(store->Create("g1", create, 16, error)) << error;
    for (int k = 0; k < 5; ++k) {
      if (k == 2) {
        ASSERT_TRUE(uninterrupted->Patch(parse(add_zone)).errors.empty());
        ASSERT_TRUE(store->AppendPatch("g1", add_zone, error)) << error;
      }
      const live::StepAnswer answer = uninterrupted->Step(parse(step(k)));
      ASSERT_EQ(answer.outcome, live::StepOutcome::kAnswered) << (answer.errors.empty() ? "" : answer.errors[0].message);
      answers.push_back(answer.document);
      ASSERT_TRUE(store->AppendStep("g1", step(k), live::EncodeStepRecord(uninterrupted->last_record()), error)) << error;
    }
  }
  auto store = SessionStore::Open(path_, true, error);
  ASSERT_TRUE(store) << error;
  const auto stored = store->Load("g1", error);
  ASSERT_TRUE(stored) << error;
  EXPECT_EQ(stored->create_body, create);
  const live::SessionSpecParse spec = live::ParseSessionSpec(parse(stored->create_body), stored->max_uavs);
  ASSERT_TRUE(spec.spec);
  live::Session rebuilt("g1", *spec.spec, stored->max_uavs);
  std::vector<std::string> replayed;
  for (const StoredEvent& event : stored->events) {
    if (event.kind == StoredEventKind::kPatch) {
      ASSERT_TRUE(rebuilt.Patch(parse(event.body)).errors.empty());
    } else {
      ASSERT_TRUE(event.record);
      const std::optional<RecordedStep> record = live::DecodeStepRecord(*event.record);
      ASSERT_TRUE(record) << *event.record;
      const live::StepAnswer answer = rebuilt.Step(parse(event.body), &*record);
      ASSERT_EQ(answer.outcome, live::StepOutcome::kAnswered);
      replayed.push_back(json::Dump(answer.document));
    }
  }
  ASSERT_EQ(replayed.size(), answers.size());
  for (std::size_t k = 0; k < answers.size(); ++k) EXPECT_EQ(replayed[k], json::Dump(answers[k])) << "step " << k;
  // The patched zone acted on the log: A, flying into it, escapes.
  EXPECT_TRUE(answers[2]["uavs"][0]["escaping"].get<bool>());
  EXPECT_FALSE(stored->last_answer);
  // Both carry on alike: a zone removed, the next step, the state.
  ASSERT_TRUE(uninterrupted->Patch(parse(remove_zone)).errors.empty());
  ASSERT_TRUE(rebuilt.Patch(parse(remove_zone)).errors.empty());
  EXPECT_EQ(text(rebuilt.Step(parse(step(5))).document), text(uninterrupted->Step(parse(step(5))).document));
  EXPECT_EQ(json::Dump(rebuilt.State()), json::Dump(uninterrupted->State()));
  EXPECT_EQ(rebuilt.State()["zones"].dump(), R"(["tfr"])");
}

}  // namespace
}  // namespace ecaso::http
