#include "campaign/store/database.hpp"

#include <sqlite3.h>
#include <sys/stat.h>

#include <cmath>
#include <limits>

namespace gp::store {

namespace {
std::string message(sqlite3* db, const std::string& what, std::string_view sql) {
  std::string m = "sqlite: " + what;
  if (db) m += ": " + std::string(sqlite3_errmsg(db));
  if (!sql.empty()) m += " [SQL: " + std::string(sql) + "]";
  return m;
}
}  // namespace

// ---------------------------------------------------------------------------
// Database

Database::Database(const std::string& path, OpenMode mode) : path_(path) {
  const int flags = mode == OpenMode::read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string m = message(db_, "cannot open '" + path + "'", {});
    sqlite3_close(db_);
    db_ = nullptr;
    throw SqlError(m, rc);
  }
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, busy_timeout_ms);
  if (mode == OpenMode::read_only) return;
  try {
    // WAL: readers (status, sqlite3) never block the writer; NORMAL sync is
    // durable across application crashes, and checkpoints are the recovery
    // point after a power cut anyway.
    exec("PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL; PRAGMA foreign_keys = ON;");
    if (journal_mode() != "wal") throw SqlError("sqlite: '" + path + "' refused WAL mode", SQLITE_ERROR);
    struct stat st {};
    if (!path.empty() && path != ":memory:" && path.rfind("file:", 0) != 0 && ::stat(path.c_str(), &st) == 0) {
      watch_ = true;
      dev_ = std::uint64_t(st.st_dev);
      ino_ = std::uint64_t(st.st_ino);
      had_pages_ = st.st_size > 0;
    }
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Database::~Database() {
  if (db_) sqlite3_close_v2(db_);
}

void Database::exec(std::string_view sql) {
  const std::string s(sql);
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string m = "sqlite: " + std::string(err ? err : sqlite3_errstr(rc)) + " [SQL: " + s + "]";
    sqlite3_free(err);
    throw SqlError(m, rc);
  }
}

Statement Database::prepare(std::string_view sql) { return Statement(db_, sql); }

void Database::check_file() const {
  if (!watch_) return;
  struct stat st {};
  const char* what = nullptr;
  if (::stat(path_.c_str(), &st) != 0) what = "was deleted";
  else if (std::uint64_t(st.st_dev) != dev_ || std::uint64_t(st.st_ino) != ino_) what = "was replaced by another file";
  else if (st.st_size == 0 && had_pages_) what = "was emptied";
  if (st.st_size > 0) had_pages_ = true;
  if (what)
    throw DatabaseLost("the results database " + path_ + " " + what +
                       " while this process had it open: nothing more is written (it would be lost). "
                       "Checkpoints are intact; restore the database (the .sqlite file with its -wal) and run again, "
                       "or run again with --recompute-lost to recompute the jobs whose rows are gone");
}

void Database::checkpoint_wal() {
  if (!watch_) return;
  const int rc = sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
  if (rc != SQLITE_OK && rc != SQLITE_BUSY && rc != SQLITE_LOCKED)
    throw SqlError(message(db_, "WAL checkpoint of '" + path_ + "' failed", {}), rc);
}

std::int64_t Database::last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }
int Database::changes() const { return sqlite3_changes(db_); }
bool Database::read_only() const { return sqlite3_db_readonly(db_, "main") == 1; }

std::string Database::journal_mode() {
  Statement s = prepare("PRAGMA journal_mode");
  s.step();
  return s.column_text(0);
}

// ---------------------------------------------------------------------------
// Statement

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db) {
  const char* tail = nullptr;
  const int rc = sqlite3_prepare_v2(db_, sql.data(), int(sql.size()), &stmt_, &tail);
  if (rc != SQLITE_OK) throw SqlError(message(db_, "cannot prepare", sql), rc);
  if (!stmt_) throw SqlError(message(nullptr, "empty statement", sql), SQLITE_MISUSE);
  // One statement per Statement: trailing SQL would be silently ignored.
  for (const char* c = tail; c && c < sql.data() + sql.size(); ++c)
    if (*c != ' ' && *c != '\n' && *c != '\t' && *c != '\r' && *c != ';') {
      sqlite3_finalize(stmt_);
      stmt_ = nullptr;
      throw SqlError(message(nullptr, "more than one statement", sql), SQLITE_MISUSE);
    }
}

Statement::~Statement() {
  if (stmt_) sqlite3_finalize(stmt_);
}

void Statement::fail(const std::string& what, int code) const { throw SqlError(message(db_, what, sql()), code); }

void Statement::check_bind(int rc, int index) {
  if (rc != SQLITE_OK) fail("cannot bind parameter " + std::to_string(index), rc);
}

Statement& Statement::bind(int index, std::int64_t v) {
  check_bind(sqlite3_bind_int64(stmt_, index, v), index);
  return *this;
}
Statement& Statement::bind(int index, double v) {
  check_bind(std::isnan(v) ? sqlite3_bind_null(stmt_, index) : sqlite3_bind_double(stmt_, index, v), index);
  return *this;
}
Statement& Statement::bind(int index, std::string_view v) {
  check_bind(sqlite3_bind_text64(stmt_, index, v.data(), v.size(), SQLITE_TRANSIENT, SQLITE_UTF8), index);
  return *this;
}
Statement& Statement::bind(int index, std::nullptr_t) {
  check_bind(sqlite3_bind_null(stmt_, index), index);
  return *this;
}

int Statement::parameter_index(const char* name) const {
  const int i = sqlite3_bind_parameter_index(stmt_, name);
  if (i == 0) fail(std::string("no parameter named '") + name + "'", SQLITE_RANGE);
  return i;
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail("step failed", rc);
}

void Statement::run() {
  if (step()) fail("statement returned rows where none were expected", SQLITE_MISUSE);
  reset();
}

void Statement::reset() { sqlite3_reset(stmt_); }

int Statement::column_count() const { return sqlite3_column_count(stmt_); }
std::string Statement::column_name(int i) const {
  const char* n = sqlite3_column_name(stmt_, i);
  return n ? n : "";
}
int Statement::column_type(int i) const { return sqlite3_column_type(stmt_, i); }
bool Statement::column_is_null(int i) const { return column_type(i) == SQLITE_NULL; }
std::int64_t Statement::column_int64(int i) const { return sqlite3_column_int64(stmt_, i); }
double Statement::column_double(int i) const {
  return column_is_null(i) ? std::numeric_limits<double>::quiet_NaN() : sqlite3_column_double(stmt_, i);
}
std::string Statement::column_text(int i) const {
  const unsigned char* t = sqlite3_column_text(stmt_, i);
  return t ? std::string(reinterpret_cast<const char*>(t), std::size_t(sqlite3_column_bytes(stmt_, i))) : std::string();
}
std::optional<std::string> Statement::column_optional_text(int i) const {
  if (column_is_null(i)) return std::nullopt;
  return column_text(i);
}
bool Statement::read_only() const { return sqlite3_stmt_readonly(stmt_) != 0; }
std::string Statement::sql() const {
  const char* s = stmt_ ? sqlite3_sql(stmt_) : nullptr;
  return s ? s : "";
}

// ---------------------------------------------------------------------------
// Transaction

Transaction::Transaction(Database& db) : db_(db) {
  db_.check_file();
  db_.exec("BEGIN IMMEDIATE");
}

Transaction::~Transaction() {
  if (done_) return;
  try {
    db_.exec("ROLLBACK");
  } catch (...) {
    // a failed rollback (the transaction was already rolled back by SQLite
    // after an error) leaves nothing to undo; destructors must not throw
  }
}

void Transaction::commit() {
  if (done_) throw SqlError("sqlite: transaction committed twice", SQLITE_MISUSE);
  db_.exec("COMMIT");
  done_ = true;
}

}  // namespace gp::store
