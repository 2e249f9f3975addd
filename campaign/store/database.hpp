#pragma once
// A thin RAII layer over the SQLite C API: a connection, prepared statements
// and transactions (SQLiteCpp's shape, no ORM). Every failure throws SqlError
// carrying the SQL text and sqlite3_errmsg. Not thread-safe: one connection
// per thread (in a campaign, one rank owns the database).
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;

namespace gp::store {

class SqlError : public std::runtime_error {
 public:
  SqlError(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
  int code() const { return code_; }  // SQLite result code (SQLITE_BUSY, SQLITE_CONSTRAINT, ...)

 private:
  int code_;
};

// The database file this connection writes to is no longer the one at its
// path (deleted, emptied into a new file or replaced): every row written from
// now on would go to an unlinked inode and be lost.
class DatabaseLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class OpenMode {
  read_write_create,  // WAL mode, busy timeout 10 s, foreign keys on
  read_only,          // for status and queries; never writes, not even pragmas
};

// What "the database" is: in WAL mode (every read-write open) the committed
// state is the .sqlite file PLUS its "-wal" file while a writer has it open
// (and after a kill, until the next open folds the WAL back in). Copying or
// moving the .sqlite file alone then loses the transactions still in the
// WAL. The writer folds the WAL into the main file at each job's end
// (checkpoint_wal) and SQLite does so when the last connection closes, so
// the .sqlite file alone holds at least every finished job. Between those,
// SQLite's own automatic checkpoint (wal_autocheckpoint, its default of
// 1000 pages, kept) bounds the WAL during long jobs.

class Statement;

class Database {
 public:
  static constexpr int busy_timeout_ms = 10000;  // a writer waits this long for a lock, ms

  explicit Database(const std::string& path, OpenMode mode = OpenMode::read_write_create);
  ~Database();
  Database(Database&& o) noexcept
      : db_(o.db_), path_(std::move(o.path_)), watch_(o.watch_), dev_(o.dev_), ino_(o.ino_), had_pages_(o.had_pages_) {
    o.db_ = nullptr;
  }
  Database& operator=(Database&&) = delete;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  // Runs one or more statements that return no rows (schema, pragmas).
  void exec(std::string_view sql);
  Statement prepare(std::string_view sql);

  std::int64_t last_insert_rowid() const;
  int changes() const;  // rows changed by the last INSERT/UPDATE/DELETE
  std::string journal_mode();
  bool read_only() const;
  // Read-write connections to a file: throws DatabaseLost if the path no
  // longer names the file opened (by device and inode), or has shrunk to
  // nothing (emptied in place). Every Transaction checks it first, so no
  // row is committed into a database that is gone.
  void check_file() const;
  // Copies the committed WAL frames into the main file (a PASSIVE
  // checkpoint: never waits for readers, so what a reader still needs stays
  // in the WAL until the next one). No-op for read-only or in-memory databases.
  void checkpoint_wal();
  const std::string& path() const { return path_; }
  sqlite3* handle() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
  bool watch_ = false;  // check_file applies (a read-write connection to a file)
  std::uint64_t dev_ = 0, ino_ = 0;
  mutable bool had_pages_ = false;  // the main file was seen non-empty (a new WAL database may be 0 bytes)
};

// A prepared statement. Parameters are 1-based (SQLite's convention), or
// named (":name"). A NaN double is stored as NULL (SQLite's rule); a NULL
// real column reads back as NaN through column_double.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(Statement&& o) noexcept : db_(o.db_), stmt_(o.stmt_) { o.stmt_ = nullptr; }
  Statement& operator=(Statement&&) = delete;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int index, std::int64_t v);
  Statement& bind(int index, int v) { return bind(index, std::int64_t(v)); }
  Statement& bind(int index, double v);
  Statement& bind(int index, std::string_view v);
  Statement& bind(int index, const char* v) { return bind(index, std::string_view(v)); }
  Statement& bind(int index, const std::string& v) { return bind(index, std::string_view(v)); }
  Statement& bind(int index, std::nullptr_t);
  template <class T>
  Statement& bind(int index, const std::optional<T>& v) {
    return v ? bind(index, *v) : bind(index, nullptr);
  }
  template <class T>
  Statement& bind(const char* name, const T& v) {
    return bind(parameter_index(name), v);
  }
  int parameter_index(const char* name) const;  // throws if the statement has no such parameter

  // Advances to the next row: true if there is one, false when done.
  bool step();
  // Runs a statement that returns no rows; throws if it returns one.
  void run();
  // Ready to step again with new bindings (bindings are kept until rebound).
  void reset();

  int column_count() const;
  std::string column_name(int i) const;
  bool column_is_null(int i) const;
  int column_type(int i) const;  // SQLITE_INTEGER, SQLITE_FLOAT, SQLITE_TEXT, SQLITE_BLOB, SQLITE_NULL
  std::int64_t column_int64(int i) const;
  double column_double(int i) const;  // NaN for NULL
  std::string column_text(int i) const;
  std::optional<std::string> column_optional_text(int i) const;
  bool read_only() const;  // true if the statement cannot change the database
  std::string sql() const;

 private:
  [[noreturn]] void fail(const std::string& what, int code) const;
  void check_bind(int rc, int index);
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// BEGIN IMMEDIATE in the constructor (takes the write lock at once, so a
// transaction never fails half-way on SQLITE_BUSY), ROLLBACK in the destructor
// unless commit() was called. Not nestable.
class Transaction {
 public:
  explicit Transaction(Database& db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Database& db_;
  bool done_ = false;
};

}  // namespace gp::store
