// The session store on its own: what is appended comes back in order after the store is closed
// and opened again, a removed session is gone, and one process at a time owns a store file.
#include "session_store.h"

#include <gtest/gtest.h>

#include <sqlite3.h>

#include <cstdio>
#include <fstream>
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
  std::string path_;
};

TEST_F(SessionStoreTest, AnAppendedLogComesBackInOrderAfterAReopen) {
  std::string error;
  {
    auto store = SessionStore::Open(path_, true, error);
    ASSERT_TRUE(store) << error;
    ASSERT_TRUE(store->Create("s1", R"({"uavs": []})", 16, error)) << error;
    ASSERT_TRUE(store->Create("s2", "{}", 8, error)) << error;
    ASSERT_TRUE(store->AppendStep("s1", R"({"step": 0})", "answer 0", error)) << error;
    ASSERT_TRUE(store->AppendPatch("s1", R"({"leave": ["A"]})", error)) << error;
    // Bytes are kept as they are, NUL included.
    ASSERT_TRUE(store->AppendStep("s1", std::string("{\"step\": 1}\0x", 13), "answer 1", error)) << error;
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
  EXPECT_EQ(s1->events[1].kind, StoredEventKind::kPatch);
  EXPECT_EQ(s1->events[1].body, R"({"leave": ["A"]})");
  EXPECT_EQ(s1->events[2].body, std::string("{\"step\": 1}\0x", 13));
  ASSERT_TRUE(s1->last_answer);
  EXPECT_EQ(*s1->last_answer, "answer 1");
  EXPECT_EQ(store->LastAnswer("s1", error).value_or(""), "answer 1");
  const auto s2 = store->Load("s2", error);
  ASSERT_TRUE(s2) << error;
  EXPECT_TRUE(s2->events.empty());
  EXPECT_FALSE(s2->last_answer);

  // A removed session takes its events with it.
  ASSERT_TRUE(store->Remove("s1", error)) << error;
  EXPECT_FALSE(store->Load("s1", error));
  sqlite3* db = nullptr;
  store.reset();
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* count = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT COUNT(*) FROM events", -1, &count, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(count), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(count, 0), 0);
  sqlite3_finalize(count);
  sqlite3_close(db);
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

}  // namespace
}  // namespace ecaso::http
