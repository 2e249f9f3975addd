// CLI conventions (campaign/cli/conventions.hpp), the usage and the help:
// a command that needs a subcommand and gets none names the cause and lists
// the subcommands, exit 2; an option whose description states its default
// shows no placeholder value beside it.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Ran {
  int status = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// grainpress with the arguments (a shell line), stdout and stderr kept apart.
Ran run_cli(const std::string& args) {
  const fs::path dir = fs::temp_directory_path() / ("gp_cli_usage_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string cmd =
      std::string(GP_BINARY) + " " + args + " >" + (dir / "out").string() + " 2>" + (dir / "err").string();
  const int rc = std::system(cmd.c_str());
  Ran r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(dir / "out"), slurp(dir / "err")};
  fs::remove_all(dir);
  return r;
}

// The line of `text` that contains `what`, empty if none.
std::string line_with(const std::string& text, const std::string& what) {
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (l.find(what) != std::string::npos) return l;
  return {};
}

}  // namespace

TEST_CASE("grainpress with no subcommand names the cause and lists the subcommands - exit 2", "[cli]") {
  const Ran r = run_cli("");
  CHECK(r.status == 2);
  INFO(r.err);
  CHECK(r.err.rfind("grainpress: no subcommand given (expected one of md, build, measure, validate, plan, run, "
                    "status, query, export)\n",
                    0) == 0);
  CHECK(r.err.find("Usage: grainpress [OPTIONS] SUBCOMMAND") != std::string::npos);
  CHECK(r.err.find("Run the full model on a LAMMPS data file") != std::string::npos);  // md's line in the list
  CHECK(r.err.find("A subcommand is required") == std::string::npos);                  // CLI11's own words
  CHECK(r.out.empty());
  const Ran b = run_cli("build");
  CHECK(b.status == 2);
  INFO(b.err);
  CHECK(b.err.rfind("grainpress build: no subcommand given (expected one of bulk, grain, packing)\n", 0) == 0);
  CHECK(b.err.find("Usage: grainpress build [OPTIONS] SUBCOMMAND") != std::string::npos);
}

TEST_CASE("An option whose description states its default shows no placeholder value in --help", "[cli]") {
  const Ran h = run_cli("--help-all");
  REQUIRE(h.status == 0);
  // --threads 0 means "all cores" (the description says so): no "=0" beside it
  std::istringstream in(h.out);
  int threads = 0;
  for (std::string l; std::getline(in, l);)
    if (l.find("--threads ") != std::string::npos) {
      INFO(l);
      ++threads;
      CHECK(l.find('=') == std::string::npos);
    }
  CHECK(threads >= 5);  // md, build (3), measure, plan, run
  CHECK(line_with(h.out, "--target ").find("=nan") == std::string::npos);
  CHECK(line_with(h.out, "--dt ").find("=0.1") != std::string::npos);  // a true default is still shown
}
