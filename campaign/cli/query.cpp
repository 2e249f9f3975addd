// grainpress query "SQL" [--db DB | --campaign FILE] [--csv | --json]
// Runs one read-only statement on the results database (a statement that
// would write is refused) and prints an aligned table, CSV (RFC 4180) or JSON.
#include "campaign/cli/query.hpp"

#include <cstdio>
#include <memory>
#include <string>

#include "campaign/cli/db_option.hpp"
#include "campaign/cli/format.hpp"
#include "campaign/store/store.hpp"

namespace gp::cli {

namespace {
struct QueryOptions {
  std::string sql, db, file;
  bool csv = false, json = false;
};
}  // namespace

void setup_query(CLI::App& app) {
  auto o = std::make_shared<QueryOptions>();
  CLI::App* sub = app.add_subcommand("query", "Run one read-only SQL statement on the results database");
  sub->add_option("sql", o->sql, "the statement, e.g. \"SELECT * FROM pressure_vs_phi\"")->required();
  sub->add_option("--db", o->db, "results database");
  sub->add_option("--campaign", o->file, "campaign YAML file (finds its default database)");
  auto* csv = sub->add_flag("--csv", o->csv, "CSV output");
  sub->add_flag("--json", o->json, "JSON output (array of objects)")->excludes(csv);
  sub->callback([o]() {
    try {
      store::Store db = store::Store::open(resolve_db(o->db, o->file), store::OpenMode::read_only);
      const store::QueryResult r = db.query(o->sql);
      const std::string text = o->csv ? to_csv(r) : o->json ? to_json(r) : to_table(r);
      std::fwrite(text.data(), 1, text.size(), stdout);
      if (!text.empty() && text.back() != '\n') std::fputc('\n', stdout);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "grainpress query: %s\n", e.what());
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace gp::cli
