// CLI conventions (issue 23, item 8): usage errors name their cause, --help
// shows the defaults, NO_COLOR is honoured on a terminal, JSON numbers are
// the shortest text that reads back to the same bits, the ETAs of a job and
// of the campaign, `status` in run order, and the completion script.
#include <fcntl.h>
#include <pty.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/cli/format.hpp"
#include "campaign/cli/json_number.hpp"
#include "campaign/cli/status.hpp"
#include "campaign/plan/plan.hpp"
#include "campaign/run/log.hpp"
#include "campaign/run/progress.hpp"
#include "campaign/spec/load_campaign.hpp"
#include "campaign/store/store.hpp"
#include "campaign_fixture.hpp"

using namespace gp_test;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Ran {
  int status = -1;
  std::string out, err;
};

// grainpress with the arguments (a shell line), stdout and stderr kept apart.
Ran run_cli(const std::string& args, const std::string& env = "") {
  const fs::path dir = scratch_dir("conventions_cli");
  const std::string cmd = env + (env.empty() ? "" : " ") + GP_BINARY + " " + args + " >" + (dir / "out").string() +
                          " 2>" + (dir / "err").string();
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(dir / "out"), slurp(dir / "err")};
}

// The line of `text` that contains `what`, empty if none.
std::string line_with(const std::string& text, const std::string& what) {
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (l.find(what) != std::string::npos) return l;
  return {};
}

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// Random finite doubles over the whole range of exponents (random bit patterns).
std::vector<double> random_doubles(std::size_t n) {
  std::mt19937_64 rng(20261219);
  std::vector<double> out;
  while (out.size() < n) {
    const std::uint64_t b = rng();
    double x;
    std::memcpy(&x, &b, sizeof x);
    if (std::isfinite(x)) out.push_back(x);
  }
  return out;
}

// The tiny campaign (campaign_fixture.hpp) run once, on a pseudo-terminal
// (script(1)) with NO_COLOR=1; its stderr and stdout as the terminal showed them.
struct TinyRun {
  fs::path dir, file, work, db;
  int status = -1;
  std::string terminal;
};
const TinyRun& tiny_run() {
  static const TinyRun r = [] {
    TinyRun t;
    t.dir = scratch_dir("conventions_tiny");
    t.file = write_campaign(t.dir, tiny_campaign_text("[1.0, 0.02]"));
    t.work = t.dir / "work";
    t.db = t.work / "results.sqlite";
    const std::string cmd = "NO_COLOR=1 TERM=xterm-256color script -qec '" + std::string(GP_BINARY) + " run " +
                            t.file.string() + " --workdir " + t.work.string() + " --threads 1' /dev/null >" +
                            (t.dir / "tty").string() + " 2>&1";
    const int rc = std::system(cmd.c_str());
    t.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    t.terminal = slurp(t.dir / "tty");
    return t;
  }();
  return r;
}

}  // namespace

// ------------------------------------------------------------ usage, help

TEST_CASE("A misspelt subcommand or option exits 2 and the message names it", "[cli]") {
  const Ran sub = run_cli("nosuch");
  CHECK(sub.status == 2);
  CHECK(sub.err.find("unknown subcommand 'nosuch'") != std::string::npos);
  CHECK(sub.err.find("md, build") != std::string::npos);  // the known ones listed
  const Ran nested = run_cli("build nosuch");
  CHECK(nested.status == 2);
  CHECK(nested.err.find("grainpress build: unknown subcommand 'nosuch' (expected one of bulk, grain, packing)") !=
        std::string::npos);
  // a misspelt option is named, not the required option it leaves unset
  const Ran opt = run_cli("md --nosuch");
  CHECK(opt.status == 2);
  CHECK(opt.err.find("grainpress md: unknown option '--nosuch'") != std::string::npos);
  const Ran extra = run_cli("status a b");
  CHECK(extra.status == 2);
  CHECK(extra.err.find("unexpected argument 'b'") != std::string::npos);
}

TEST_CASE(
    "grainpress md --help shows every default (dt 0.1 - eps_p 1 - cap r0 - skin 0.3) and none for a required option",
    "[cli]") {
  const Ran h = run_cli("md --help");
  REQUIRE(h.status == 0);
  INFO(h.out);
  CHECK(line_with(h.out, "--dt ").find("=0.1") != std::string::npos);
  CHECK(line_with(h.out, "--eps-p ").find("=1") != std::string::npos);
  CHECK(line_with(h.out, "--cap ").find("=r0") != std::string::npos);
  CHECK(line_with(h.out, "--skin ").find("=0.3") != std::string::npos);
  CHECK(line_with(h.out, "--steps ").find('=') == std::string::npos);  // required: its 0 is no default
  CHECK(h.out.find("Usage: grainpress md") != std::string::npos);
}

TEST_CASE("grainpress --help-all shows the help of every subcommand - nested ones too - with their defaults", "[cli]") {
  const Ran h = run_cli("--help-all");
  REQUIRE(h.status == 0);
  for (const char* u : {"Usage: grainpress md", "Usage: grainpress build bulk", "Usage: grainpress measure moduli",
                        "Usage: grainpress run", "Usage: grainpress status"}) {
    INFO(u);
    CHECK(h.out.find(u) != std::string::npos);
  }
  CHECK(line_with(h.out, "--phi-points").find("=1000000") != std::string::npos);  // build's default
}

TEST_CASE("The bash completion script lists every subcommand and each one's options", "[cli]") {
  const Ran c = run_cli("--completion bash");
  REQUIRE(c.status == 0);
  CHECK(line_with(c.out, "[\"_\"]=").find("md build measure validate plan run status query export") !=
        std::string::npos);
  CHECK(line_with(c.out, "[\"_ md\"]=").find("--dt") != std::string::npos);
  CHECK(line_with(c.out, "[\"_ build bulk\"]=").find("--side") != std::string::npos);
  CHECK(line_with(c.out, "[\"_ run\"]=").find("--replace-plan") != std::string::npos);
  // and bash completes with it
  const fs::path dir = scratch_dir("conventions_completion");
  std::ofstream(dir / "c.bash") << c.out;
  const std::string cmd = "bash -c 'source " + (dir / "c.bash").string() +
                          "; COMP_WORDS=(grainpress build bulk --si); COMP_CWORD=3; _grainpress; "
                          "echo \"${COMPREPLY[@]}\"' >" +
                          (dir / "out").string();
  REQUIRE(std::system(cmd.c_str()) == 0);
  CHECK(slurp(dir / "out") == "--side\n");
}

// ------------------------------------------------------------ NO_COLOR

TEST_CASE("Colour is allowed on a terminal only - and never when NO_COLOR is set to something", "[cli][run]") {
  int master = -1, slave = -1;
  REQUIRE(openpty(&master, &slave, nullptr, nullptr, nullptr) == 0);
  const char* old = std::getenv("NO_COLOR");
  const std::string saved = old ? old : "";
  ::unsetenv("NO_COLOR");
  CHECK(gp::run::colour_allowed(slave));
  ::setenv("NO_COLOR", "", 1);  // empty: as unset (no-color.org)
  CHECK(gp::run::colour_allowed(slave));
  ::setenv("NO_COLOR", "1", 1);
  CHECK_FALSE(gp::run::colour_allowed(slave));
  ::unsetenv("NO_COLOR");
  const fs::path f = scratch_dir("conventions_colour") / "file";
  std::ofstream(f) << "";
  const int fd = ::open(f.c_str(), O_RDONLY);
  CHECK_FALSE(gp::run::colour_allowed(fd));  // not a terminal
  ::close(fd);
  ::close(master);
  ::close(slave);
  if (old) ::setenv("NO_COLOR", saved.c_str(), 1);
}

TEST_CASE("With NO_COLOR a run on a terminal prints no ANSI escape - without it the log is coloured", "[cli][run]") {
  const TinyRun& t = tiny_run();
  REQUIRE(t.status == 0);
  INFO(t.terminal);
  CHECK(t.terminal.find("campaign tiny") != std::string::npos);  // the log reached the terminal
  CHECK(t.terminal.find('\033') == std::string::npos);
  // the control: the same terminal without NO_COLOR (a run with nothing left to do)
  const fs::path out = t.dir / "tty_colour";
  const std::string cmd = "TERM=xterm-256color script -qec 'env -u NO_COLOR " + std::string(GP_BINARY) + " run " +
                          t.file.string() + " --workdir " + t.work.string() + " --threads 1' /dev/null >" +
                          out.string() + " 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  CHECK(slurp(out).find("\033[") != std::string::npos);
}

// ------------------------------------------------------------ JSON numbers

TEST_CASE("A JSON number is the shortest text that reads back to the same bits - NaN and infinity are null", "[cli]") {
  CHECK(gp::cli::json_number(0.408647) == "0.408647");
  CHECK(gp::cli::json_number(0.1) == "0.1");
  CHECK(gp::cli::json_number(1e-300) == "1e-300");
  CHECK(gp::cli::json_number(std::numeric_limits<double>::quiet_NaN()) == "null");
  CHECK(gp::cli::json_number(-std::numeric_limits<double>::infinity()) == "null");
  for (double x : random_doubles(20000)) {
    const std::string s = gp::cli::json_number(x);
    char* end = nullptr;
    const double back = std::strtod(s.c_str(), &end);
    INFO(s);
    REQUIRE(*end == '\0');
    REQUIRE(bits(back) == bits(x));
  }
}

TEST_CASE("cli::to_json prints every stored double so it reads back to the same bits - and infinity as null",
          "[store]") {
  const fs::path path = scratch_dir("conventions_json") / "db.sqlite";
  { gp::store::Store::open(path.string()); }  // the schema
  const std::vector<double> xs = random_doubles(2000);
  {
    sqlite3* db = nullptr;
    REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
    REQUIRE(sqlite3_exec(db, "CREATE TABLE t (k INTEGER, x REAL)", nullptr, nullptr, nullptr) == SQLITE_OK);
    sqlite3_stmt* s = nullptr;
    REQUIRE(sqlite3_prepare_v2(db, "INSERT INTO t VALUES (?1, ?2)", -1, &s, nullptr) == SQLITE_OK);
    sqlite3_exec(db, "BEGIN", nullptr, nullptr, nullptr);
    for (std::size_t k = 0; k <= xs.size(); ++k) {
      sqlite3_bind_int64(s, 1, std::int64_t(k));
      sqlite3_bind_double(s, 2, k < xs.size() ? xs[k] : std::numeric_limits<double>::infinity());
      REQUIRE(sqlite3_step(s) == SQLITE_DONE);
      sqlite3_reset(s);
    }
    sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
    sqlite3_finalize(s);
    sqlite3_close(db);
  }
  gp::store::Store db = gp::store::Store::open(path.string(), gp::store::OpenMode::read_only);
  const std::string json = gp::cli::to_json(db.query("SELECT x FROM t ORDER BY k"));
  CHECK(gp::cli::to_json(db.query("SELECT 0.408647 AS x")).find("\"x\": 0.408647}") != std::string::npos);
  std::vector<std::string> values;
  for (std::size_t at = json.find("\"x\": "); at != std::string::npos; at = json.find("\"x\": ", at + 1)) {
    const std::size_t b = at + 5;
    values.push_back(json.substr(b, json.find('}', b) - b));
  }
  REQUIRE(values.size() == xs.size() + 1);
  for (std::size_t k = 0; k < xs.size(); ++k) {
    INFO(values[k]);
    char* end = nullptr;
    const double back = std::strtod(values[k].c_str(), &end);
    REQUIRE(*end == '\0');
    REQUIRE(bits(back) == bits(xs[k]));
  }
  CHECK(values.back() == "null");  // infinity: JSON has none
}

// ------------------------------------------------------------ ETA

TEST_CASE("The job's ETA to its stop is the first stop condition met at the current rate", "[run]") {
  using gp::run::seconds_to_stop;
  gp::campaign::StopSpec strain_stop;
  strain_stop.volumetric_strain = 0.09;
  // per-edge strain 0.01 of 0.03 done at 1e-4 per tau, dt 0.1, 100 steps/s:
  // 0.02 / 1e-5 = 2000 steps = 20 s
  CHECK(seconds_to_stop(strain_stop, 0.6, 0, 0.01, 1e-4, 0.1, 100, NAN) == Approx(20.0).epsilon(1e-12));
  gp::campaign::StopSpec both = strain_stop;
  both.phi = 0.6 * std::exp(0.03);  // 0.01 more per-edge strain (phi ~ exp(3 eps)): 10 s, first
  CHECK(seconds_to_stop(both, 0.6, 0, 0.01, 1e-4, 0.1, 100, NAN) == Approx(10.0).epsilon(1e-12));
  gp::campaign::StopSpec pressure;
  pressure.pressure = 1e-3;  // 5e-4 to go at 1e-4 per second: 5 s
  CHECK(seconds_to_stop(pressure, 0.6, 5e-4, 0.01, 1e-4, 0.1, 100, 1e-4) == Approx(5.0).epsilon(1e-12));
  CHECK(std::isnan(seconds_to_stop(pressure, 0.6, 5e-4, 0.01, 1e-4, 0.1, 100, -1e-4)));  // not rising: no estimate
  CHECK(std::isnan(seconds_to_stop(strain_stop, 0.6, 0, 0.01, 1e-4, 0.1, 0, NAN)));      // no speed yet
  CHECK(gp::run::human_duration(20) == "20 s");
  CHECK(gp::run::human_duration(3 * 3600) == "3.0 h");
  CHECK(gp::run::human_duration(NAN) == "-");
}

TEST_CASE("The campaign's remaining time is the planned particle-steps left over the speed measured in this run",
          "[run]") {
  gp::campaign::Plan plan;
  for (const char* id : {"a", "b", "c"}) {
    gp::campaign::PlannedJob j;
    j.id = id;
    j.particle_steps = 1e6;
    plan.jobs.push_back(j);
  }
  std::map<std::string, gp::store::JobStatus> st{{"a", gp::store::JobStatus::done}};
  gp::run::CampaignEta serial(plan, 1);
  // before any job finished: the plan's cost figure (100 ns: 3e6 particle-steps in 0.3 s)
  CHECK(serial.remaining({}, {}).find("3 of 3 jobs left, ~0 s") != std::string::npos);
  CHECK(serial.remaining({}, {}).find("cost figure") != std::string::npos);
  serial.finished(true, 2.0, 2'000'000);  // 1e6 particle-steps per second
  const std::string line = serial.remaining(st, {"a"});
  INFO(line);
  CHECK(line.find("2 of 3 jobs left, ~2 s (estimate") != std::string::npos);
  CHECK(line.find("measured over 1 job(s)") != std::string::npos);
  gp::run::CampaignEta mpi(plan, 2);  // two workers at once: half the time
  mpi.finished(true, 2.0, 2'000'000);
  CHECK(mpi.remaining(st, {"a"}).find("~1 s") != std::string::npos);
  st["b"] = gp::store::JobStatus::failed;  // failed in this run: not retried, not left
  CHECK(serial.remaining(st, {"a", "b"}).find("1 of 3 jobs left") != std::string::npos);
}

TEST_CASE("A run logs the campaign's remaining estimate at each job start and finish", "[run]") {
  const TinyRun& t = tiny_run();
  REQUIRE(t.status == 0);
  INFO(t.terminal);
  CHECK(t.terminal.find("jobs left, ~") != std::string::npos);
  CHECK(t.terminal.find("measured over") != std::string::npos);
  CHECK(t.terminal.find("campaign: all ") != std::string::npos);
}

// ------------------------------------------------------------ status

TEST_CASE("grainpress status lists the jobs in the order the run takes them (the plan's) - not by id", "[cli][run]") {
  const TinyRun& t = tiny_run();
  REQUIRE(t.status == 0);
  std::vector<std::string> plan_ids;
  for (const auto& j : gp::campaign::make_plan(gp::campaign::load_campaign(t.file.string())).jobs)
    plan_ids.push_back(j.id);
  std::vector<std::string> sorted = plan_ids;
  std::sort(sorted.begin(), sorted.end());
  REQUIRE(sorted != plan_ids);  // else the order would not be tested
  {
    gp::store::Store db = gp::store::Store::open(t.db.string(), gp::store::OpenMode::read_only);
    CHECK(gp::cli::run_order(db, t.file.string()) == plan_ids);
    CHECK(gp::cli::run_order(db, "") == plan_ids);  // one submit: first planned = plan order
  }
  const auto order_in = [&](const std::string& text) {
    std::vector<std::pair<std::size_t, std::string>> at;
    for (const std::string& id : plan_ids) at.emplace_back(text.find(id), id);
    std::sort(at.begin(), at.end());
    std::vector<std::string> ids;
    for (const auto& [pos, id] : at)
      if (pos != std::string::npos) ids.push_back(id);
    return ids;
  };
  for (const std::string& args :
       {"status " + t.file.string() + " --db " + t.db.string(), "status --db " + t.db.string(),
        "status --json " + t.file.string() + " --db " + t.db.string()}) {
    INFO(args);
    const Ran s = run_cli(args);
    REQUIRE(s.status == 0);
    CHECK(order_in(s.out) == plan_ids);
  }
}
