// The crash-safe store of live sessions (`ecaso serve --session-store PATH`), an SQLite file.
//
// Event sourcing: a session's Controller is deterministic given its inputs and the wall clock's
// facts of each step, so the store keeps each session's create document and every accepted
// request that changed it (step bodies, each with its step's record of those facts, and applied
// PATCHes), in order. Replaying them in a fresh session worker rebuilds the session as it was,
// bit for bit: its last answer is regenerated, and its later answers are those of a run that
// never stopped. Each append is committed
// before the answer is sent, so an answer a client saw is never lost: WAL with synchronous=NORMAL
// by default (durable against a restart or a kill of the service), or FULL (an fsync per commit:
// durable against a power loss too).
//
// One process owns a store: the file is held with SQLite's exclusive locking mode, and a
// second server on it fails to start. Not for concurrent processes; thread-safe within one.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace ecaso::http {

/// `--session-store none` turns the store off.
inline constexpr const char* kNoSessionStore = "none";
inline constexpr const char* kDefaultSessionStore = "ecaso-sessions.db";

enum class StoredEventKind { kStep = 1, kPatch = 2 };

struct StoredEvent {
  StoredEventKind kind = StoredEventKind::kStep;
  std::string body;  ///< the request body exactly as the client sent it
  /// A step's record (step_record.h); absent for a patch, and for a step stored by a store of
  /// schema 1, which kept the last answer instead.
  std::optional<std::string> record;
};

/// What a session is rebuilt from.
struct StoredSession {
  std::string id;
  std::string create_body;
  int max_uavs = 0;            ///< the --max-uavs it was created under (joins are checked against it)
  double last_used_unix = 0;   ///< wall clock, s: its create or its last step or patch
  std::vector<StoredEvent> events;
  /// Schema 1 stores only: the last step's answer, bytes as sent (its steps have no records).
  std::optional<std::string> last_answer;
};

/// A stored session's id and when it was last used, for expiry.
struct StoredSessionHead {
  std::string id;
  double last_used_unix = 0;
};

class SessionStore {
 public:
  /// Opens (creating when absent) the store at `path`; nullptr with `error` saying why (a file
  /// that is not a store, another process holding it, a directory that cannot be written).
  /// `full_sync`: synchronous=FULL, else NORMAL.
  static std::unique_ptr<SessionStore> Open(const std::string& path, bool full_sync, std::string& error);
  ~SessionStore();
  SessionStore(const SessionStore&) = delete;
  SessionStore& operator=(const SessionStore&) = delete;

  // Each write is one committed transaction; false with `error` when it did not commit.
  bool Create(const std::string& id, const std::string& create_body, int max_uavs, std::string& error);
  bool AppendStep(const std::string& id, const std::string& body, const std::string& record, std::string& error);
  bool AppendPatch(const std::string& id, const std::string& body, std::string& error);
  /// Removes a session and its events (ended, expired or lost).
  bool Remove(const std::string& id, std::string& error);

  std::vector<StoredSessionHead> Sessions(std::string& error);
  std::optional<StoredSession> Load(const std::string& id, std::string& error);
  /// The last answer a schema-1 store kept for the session; nullopt once a step with a record
  /// followed it (the worker then regenerates the answer).
  std::optional<std::string> LastAnswer(const std::string& id, std::string& error);

  const std::string& path() const { return path_; }

 private:
  SessionStore() = default;
  bool Exec(const char* sql, std::string& error);
  bool Append(const std::string& id, StoredEventKind kind, const std::string& body, const std::string* record,
              std::string& error);
  sqlite3_stmt* Prepared(int which, const char* sql, std::string& error);

  std::string path_;
  std::mutex mutex_;  // one transaction at a time on the one connection
  sqlite3* db_ = nullptr;
  std::vector<sqlite3_stmt*> statements_;
};

}  // namespace ecaso::http
