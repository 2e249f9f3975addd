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

enum class OpenMode {
  read_write_create,  // WAL mode, busy timeout 10 s, foreign keys on
  read_only,          // for status and queries; never writes, not even pragmas
};

class Statement;

class Database {
 public:
  static constexpr int busy_timeout_ms = 10000;  // a writer waits this long for a lock, ms

  explicit Database(const std::string& path, OpenMode mode = OpenMode::read_write_create);
  ~Database();
  Database(Database&& o) noexcept : db_(o.db_), path_(std::move(o.path_)) { o.db_ = nullptr; }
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
  const std::string& path() const { return path_; }
  sqlite3* handle() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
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
