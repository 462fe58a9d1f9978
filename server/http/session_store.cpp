#include "session_store.h"

#include <sqlite3.h>

#include <chrono>

namespace ecaso::http {
namespace {

// 2: each step event holds its record, and sessions.last_answer is left NULL; a schema-1 store
// is upgraded in place (its sessions replay as they did, their last answer as stored).
constexpr int kSchemaVersion = 2;

// Prepared statements, by index into SessionStore::statements_.
enum Statement {
  kInsertSession,
  kInsertEvent,
  kUpdateAfterStep,
  kUpdateAfterPatch,
  kDeleteEvents,
  kDeleteSession,
  kSelectHeads,
  kSelectSession,
  kSelectEvents,
  kSelectLastAnswer,
  kStatementCount
};

double NowUnix() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string Text(sqlite3_stmt* statement, int column) {
  const void* data = sqlite3_column_blob(statement, column);
  const int size = sqlite3_column_bytes(statement, column);
  return data ? std::string(static_cast<const char*>(data), static_cast<std::size_t>(size)) : std::string();
}

// Resets a statement and its bindings when a use of it ends, however it ends.
class Use {
 public:
  explicit Use(sqlite3_stmt* statement) : statement_(statement) {}
  ~Use() {
    if (statement_) {
      sqlite3_reset(statement_);
      sqlite3_clear_bindings(statement_);
    }
  }
  Use(const Use&) = delete;
  Use& operator=(const Use&) = delete;

 private:
  sqlite3_stmt* statement_;
};

bool Bind(sqlite3_stmt* s, int at, const std::string& text) {
  return sqlite3_bind_blob64(s, at, text.data(), text.size(), SQLITE_STATIC) == SQLITE_OK;
}

}  // namespace

std::unique_ptr<SessionStore> SessionStore::Open(const std::string& path, bool full_sync, std::string& error) {
  std::unique_ptr<SessionStore> store(new SessionStore());
  store->path_ = path;
  store->statements_.assign(kStatementCount, nullptr);
  const int opened = sqlite3_open_v2(path.c_str(), &store->db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE |
                                                                    SQLITE_OPEN_NOMUTEX, nullptr);
  if (opened != SQLITE_OK) {
    error = "cannot open the session store " + path + ": " +
            (store->db_ ? sqlite3_errmsg(store->db_) : sqlite3_errstr(opened));
    return nullptr;
  }
  sqlite3_extended_result_codes(store->db_, 1);
  // Whatever step meets another owner's lock first, say so rather than what it was doing.
  const auto held_elsewhere = [&] {
    if ((sqlite3_errcode(store->db_) & 0xff) != SQLITE_BUSY) return false;
    error = "the session store " + path + " is in use by another process (" + sqlite3_errmsg(store->db_) + ")";
    return true;
  };
  // Exclusive locking before WAL: the WAL index then lives in this process's memory (no -shm
  // file), and the write lock taken below is held until close, so a second server cannot share it.
  // synchronous=FULL syncs the WAL at each commit: a committed step survives a power loss, not
  // only a SIGKILL. NORMAL syncs only at checkpoints: a power loss may undo the last commits.
  if (!store->Exec("PRAGMA locking_mode=EXCLUSIVE", error)) return nullptr;
  {
    sqlite3_stmt* mode = nullptr;
    if (sqlite3_prepare_v2(store->db_, "PRAGMA journal_mode=WAL", -1, &mode, nullptr) != SQLITE_OK) {
      if (!held_elsewhere())
        error = "the session store " + path + " is not an SQLite database: " + sqlite3_errmsg(store->db_);
      return nullptr;
    }
    const int stepped = sqlite3_step(mode);
    const std::string got = stepped == SQLITE_ROW ? Text(mode, 0) : std::string();
    sqlite3_finalize(mode);
    if (stepped != SQLITE_ROW && held_elsewhere()) return nullptr;
    if (stepped != SQLITE_ROW || got != "wal") {
      error = "the session store " + path + " cannot use write-ahead logging: " +
              (stepped == SQLITE_ROW ? "journal mode " + got : std::string(sqlite3_errmsg(store->db_)));
      return nullptr;
    }
  }
  if (!store->Exec(full_sync ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL", error)) return nullptr;
  // A checkpoint leaves the WAL file at the size of the largest commit (a 1,000-UAV answer is
  // megabytes); this trims it back after each one.
  if (!store->Exec("PRAGMA journal_size_limit=8388608", error)) return nullptr;
  if (!store->Exec("BEGIN EXCLUSIVE", error)) {
    if (!held_elsewhere()) error = "cannot lock the session store " + path + ": " + error;
    return nullptr;
  }
  int version = 0;
  {
    sqlite3_stmt* read = nullptr;
    if (sqlite3_prepare_v2(store->db_, "PRAGMA user_version", -1, &read, nullptr) == SQLITE_OK &&
        sqlite3_step(read) == SQLITE_ROW)
      version = sqlite3_column_int(read, 0);
    sqlite3_finalize(read);
  }
  if (version != 0 && version != 1 && version != kSchemaVersion) {
    error = "the session store " + path + " has schema version " + std::to_string(version) + "; this ecaso reads " +
            std::to_string(kSchemaVersion);
    return nullptr;
  }
  const char* schema =
      "CREATE TABLE IF NOT EXISTS sessions (id TEXT PRIMARY KEY, create_body BLOB NOT NULL, "
      "  max_uavs INTEGER NOT NULL, events INTEGER NOT NULL DEFAULT 0, last_answer BLOB, last_used REAL NOT NULL);"
      "CREATE TABLE IF NOT EXISTS events (session TEXT NOT NULL, seq INTEGER NOT NULL, kind INTEGER NOT NULL, "
      "  body BLOB NOT NULL, record BLOB, PRIMARY KEY (session, seq));";
  const char* upgrade = version == 1 ? "ALTER TABLE events ADD COLUMN record BLOB;" : "";
  const std::string setup = std::string(schema) + upgrade + "PRAGMA user_version=" + std::to_string(kSchemaVersion) + ";COMMIT";
  if (!store->Exec(setup.c_str(), error)) {
    error = "cannot set up the session store " + path + ": " + error;
    return nullptr;
  }
  return store;
}

SessionStore::~SessionStore() {
  for (sqlite3_stmt* s : statements_) sqlite3_finalize(s);
  sqlite3_close(db_);
}

bool SessionStore::Exec(const char* sql, std::string& error) {
  char* message = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &message) == SQLITE_OK) return true;
  error = message ? message : sqlite3_errmsg(db_);
  sqlite3_free(message);
  return false;
}

sqlite3_stmt* SessionStore::Prepared(int which, const char* sql, std::string& error) {
  sqlite3_stmt*& s = statements_[static_cast<std::size_t>(which)];
  if (!s && sqlite3_prepare_v3(db_, sql, -1, SQLITE_PREPARE_PERSISTENT, &s, nullptr) != SQLITE_OK) {
    error = sqlite3_errmsg(db_);
    s = nullptr;
  }
  return s;
}

bool SessionStore::Create(const std::string& id, const std::string& create_body, int max_uavs, std::string& error) {
  std::lock_guard lock(mutex_);
  sqlite3_stmt* s = Prepared(kInsertSession,
                             "INSERT OR REPLACE INTO sessions (id, create_body, max_uavs, events, last_answer, last_used) "
                             "VALUES (?1, ?2, ?3, 0, NULL, ?4)",
                             error);
  if (!s) return false;
  const Use use(s);
  if (!Bind(s, 1, id) || !Bind(s, 2, create_body) || sqlite3_bind_int(s, 3, max_uavs) != SQLITE_OK ||
      sqlite3_bind_double(s, 4, NowUnix()) != SQLITE_OK || sqlite3_step(s) != SQLITE_DONE) {
    error = sqlite3_errmsg(db_);
    return false;
  }
  return true;
}

bool SessionStore::Append(const std::string& id, StoredEventKind kind, const std::string& body,
                          const std::string* record, std::string& error) {
  std::lock_guard lock(mutex_);
  sqlite3_stmt* insert = Prepared(kInsertEvent,
                                  "INSERT INTO events (session, seq, kind, body, record) "
                                  "SELECT id, events, ?2, ?3, ?4 FROM sessions WHERE id = ?1",
                                  error);
  sqlite3_stmt* update =
      record ? Prepared(kUpdateAfterStep,
                        "UPDATE sessions SET events = events + 1, last_answer = NULL, last_used = ?3 WHERE id = ?1", error)
             : Prepared(kUpdateAfterPatch, "UPDATE sessions SET events = events + 1, last_used = ?3 WHERE id = ?1",
                        error);
  if (!insert || !update) return false;
  if (!Exec("BEGIN IMMEDIATE", error)) return false;
  bool ok = false;
  {
    const Use use_insert(insert), use_update(update);
    ok = Bind(insert, 1, id) && sqlite3_bind_int(insert, 2, static_cast<int>(kind)) == SQLITE_OK &&
         Bind(insert, 3, body) && (!record || Bind(insert, 4, *record)) && sqlite3_step(insert) == SQLITE_DONE &&
         sqlite3_changes(db_) == 1 && Bind(update, 1, id) &&
         sqlite3_bind_double(update, 3, NowUnix()) == SQLITE_OK && sqlite3_step(update) == SQLITE_DONE;
    if (!ok) error = sqlite3_changes(db_) == 0 ? "session " + id + " is not in the store" : sqlite3_errmsg(db_);
  }
  if (ok) ok = Exec("COMMIT", error);
  if (!ok) {
    std::string ignored;
    Exec("ROLLBACK", ignored);
  }
  return ok;
}

bool SessionStore::AppendStep(const std::string& id, const std::string& body, const std::string& record,
                              std::string& error) {
  return Append(id, StoredEventKind::kStep, body, &record, error);
}

bool SessionStore::AppendPatch(const std::string& id, const std::string& body, std::string& error) {
  return Append(id, StoredEventKind::kPatch, body, nullptr, error);
}

bool SessionStore::Remove(const std::string& id, std::string& error) {
  std::lock_guard lock(mutex_);
  sqlite3_stmt* events = Prepared(kDeleteEvents, "DELETE FROM events WHERE session = ?1", error);
  sqlite3_stmt* session = Prepared(kDeleteSession, "DELETE FROM sessions WHERE id = ?1", error);
  if (!events || !session || !Exec("BEGIN IMMEDIATE", error)) return false;
  bool ok = false;
  {
    const Use use_events(events), use_session(session);
    ok = Bind(events, 1, id) && sqlite3_step(events) == SQLITE_DONE && Bind(session, 1, id) &&
         sqlite3_step(session) == SQLITE_DONE;
    if (!ok) error = sqlite3_errmsg(db_);
  }
  if (ok) ok = Exec("COMMIT", error);
  if (!ok) {
    std::string ignored;
    Exec("ROLLBACK", ignored);
  }
  return ok;
}

std::vector<StoredSessionHead> SessionStore::Sessions(std::string& error) {
  std::lock_guard lock(mutex_);
  std::vector<StoredSessionHead> out;
  sqlite3_stmt* s = Prepared(kSelectHeads, "SELECT id, last_used FROM sessions ORDER BY id", error);
  if (!s) return out;
  const Use use(s);
  int stepped = SQLITE_ROW;
  while ((stepped = sqlite3_step(s)) == SQLITE_ROW) out.push_back({Text(s, 0), sqlite3_column_double(s, 1)});
  if (stepped != SQLITE_DONE) error = sqlite3_errmsg(db_);
  return out;
}

std::optional<StoredSession> SessionStore::Load(const std::string& id, std::string& error) {
  std::lock_guard lock(mutex_);
  sqlite3_stmt* head = Prepared(
      kSelectSession, "SELECT create_body, max_uavs, last_used, last_answer FROM sessions WHERE id = ?1", error);
  sqlite3_stmt* events =
      Prepared(kSelectEvents, "SELECT kind, body, record FROM events WHERE session = ?1 ORDER BY seq", error);
  if (!head || !events) return std::nullopt;
  StoredSession out;
  out.id = id;
  {
    const Use use(head);
    if (!Bind(head, 1, id) || sqlite3_step(head) != SQLITE_ROW) {
      error = "session " + id + " is not in the store";
      return std::nullopt;
    }
    out.create_body = Text(head, 0);
    out.max_uavs = sqlite3_column_int(head, 1);
    out.last_used_unix = sqlite3_column_double(head, 2);
    if (sqlite3_column_type(head, 3) != SQLITE_NULL) out.last_answer = Text(head, 3);
  }
  const Use use(events);
  if (!Bind(events, 1, id)) return std::nullopt;
  int stepped = SQLITE_ROW;
  while ((stepped = sqlite3_step(events)) == SQLITE_ROW)
    out.events.push_back({static_cast<StoredEventKind>(sqlite3_column_int(events, 0)), Text(events, 1),
                          sqlite3_column_type(events, 2) == SQLITE_NULL ? std::nullopt
                                                                        : std::optional<std::string>(Text(events, 2))});
  if (stepped != SQLITE_DONE) {
    error = sqlite3_errmsg(db_);
    return std::nullopt;
  }
  return out;
}

std::optional<std::string> SessionStore::LastAnswer(const std::string& id, std::string& error) {
  std::lock_guard lock(mutex_);
  sqlite3_stmt* s = Prepared(kSelectLastAnswer, "SELECT last_answer FROM sessions WHERE id = ?1", error);
  if (!s) return std::nullopt;
  const Use use(s);
  if (!Bind(s, 1, id) || sqlite3_step(s) != SQLITE_ROW || sqlite3_column_type(s, 0) == SQLITE_NULL) {
    error = "no stored answer for session " + id;
    return std::nullopt;
  }
  return Text(s, 0);
}

}  // namespace ecaso::http
