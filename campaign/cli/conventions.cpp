#include "campaign/cli/conventions.hpp"

#include <cstdio>
#include <functional>
#include <vector>

namespace gp::cli {

namespace {

std::vector<const CLI::App*> visible_subcommands(const CLI::App& app) {
  std::vector<const CLI::App*> out;
  for (const CLI::App* s : app.get_subcommands([](const CLI::App* a) { return !a->get_group().empty(); }))
    out.push_back(s);
  return out;
}

// The deepest subcommand the command line chose (the app itself if none).
CLI::App* chosen(CLI::App& app) {
  CLI::App* a = &app;
  while (!a->get_subcommands().empty()) a = a->get_subcommands().front();
  return a;
}

std::string names_of(const std::vector<const CLI::App*>& subs) {
  std::string out;
  for (const CLI::App* s : subs) out += (out.empty() ? "" : ", ") + s->get_name();
  return out;
}

}  // namespace

void setup_conventions(CLI::App& app) {
  app.name("grainpress");  // "Usage: grainpress ...", whatever path it was run by
  app.option_defaults()->always_capture_default();
  // Once every subcommand is added (before the arguments are read): a
  // required option's captured value is no default, so --help shows none.
  // Nor does an option whose description says its own default ("(default:
  // all cores)"): its captured value (0) is a placeholder, not the default.
  app.preparse_callback([&app](std::size_t) {
    const std::function<void(CLI::App&)> walk = [&walk](CLI::App& a) {
      for (CLI::Option* o : a.get_options())
        if (o->get_required() || o->get_description().find("(default") != std::string::npos) o->default_str("");
      for (CLI::App* s : a.get_subcommands([](CLI::App*) { return true; })) walk(*s);
    };
    walk(app);
  });
  app.add_flag_callback(
         "--help-all",
         [&app]() {
           std::fputs(help_all(app).c_str(), stdout);
           throw CLI::Success();
         },
         "Print the help of every subcommand and exit")
      ->trigger_on_parse();
  app.add_option_function<std::string>(
         "--completion",
         [&app](const std::string&) {
           std::fputs(bash_completion(app).c_str(), stdout);
           throw CLI::Success();
         },
         "print a bash completion script and exit")
      ->check(CLI::IsMember({"bash"}))
      ->trigger_on_parse()
      ->group("");  // hidden: for the build, not for users
}

// A command that needs a subcommand was given none.
bool no_subcommand(CLI::App& app) {
  const CLI::App* sub = chosen(app);
  return app.remaining(true).empty() && sub->get_require_subcommand_min() > 0 && !visible_subcommands(*sub).empty();
}

std::string usage_cause(CLI::App& app) {
  if (no_subcommand(app))
    return "no subcommand given (expected one of " + names_of(visible_subcommands(*chosen(app))) + ")";
  const std::vector<std::string> extras = app.remaining(true);
  if (extras.empty()) return {};
  const CLI::App* sub = chosen(app);
  const std::string& x = extras.front();
  if (x.size() > 1 && x[0] == '-') return "unknown option '" + x + "'";
  const std::vector<const CLI::App*> subs = visible_subcommands(*sub);
  if (!subs.empty() && sub->get_subcommands().empty())
    return "unknown subcommand '" + x + "' (expected one of " + names_of(subs) + ")";
  return "unexpected argument '" + x + "'";
}

int exit_usage(CLI::App& app, const CLI::ParseError& e) {
  if (e.get_exit_code() == 0) return app.exit(e);
  const std::string cause = usage_cause(app);
  if (cause.empty()) {
    app.exit(e);
  } else {
    std::string who = "grainpress";
    for (const CLI::App* a = chosen(app); a != &app; a = a->get_parent()) who.insert(10, " " + a->get_name());
    // with no subcommand, what there is to choose from: the command's usage and subcommands
    if (no_subcommand(app)) {
      const CLI::App* sub = chosen(app);
      const std::string parent = sub == &app ? std::string() : who.substr(0, who.rfind(' '));  // "grainpress" for build
      std::fprintf(stderr, "%s: %s\n\n%s", who.c_str(), cause.c_str(), sub->help(parent).c_str());
      return 2;
    }
    std::fprintf(stderr, "%s: %s\nRun with --help for more information.\n", who.c_str(), cause.c_str());
  }
  return 2;
}

std::string help_all(const CLI::App& app) {
  std::string out = app.help();
  const std::function<void(const CLI::App&, const std::string&)> walk = [&](const CLI::App& a,
                                                                            const std::string& path) {
    for (const CLI::App* s : visible_subcommands(a)) {
      // a heading line ("grainpress build bulk:", a section for help2man),
      // then the description and, after a blank line, the usage and options
      const std::string name = path + " " + s->get_name();
      std::string h = s->help(path);
      if (const auto u = h.find("\nUsage: "); u != std::string::npos) h.insert(u, "\n");
      out += '\n';
      out += name;
      out += ":\n\n";
      out += h;
      walk(*s, name);
    }
  };
  walk(app, app.get_name());
  return out;
}

std::string bash_completion(const CLI::App& app) {
  // One entry per command path ("_", "_ build", "_ build bulk"): the words
  // that may follow it (its subcommands and options).
  std::string table;
  const std::function<void(const CLI::App&, const std::string&)> walk = [&](const CLI::App& a,
                                                                            const std::string& path) {
    std::string words;
    for (const CLI::App* s : visible_subcommands(a)) words += (words.empty() ? "" : " ") + s->get_name();
    for (const CLI::Option* o : a.get_options()) {
      if (o->get_group().empty()) continue;
      for (const std::string& n : o->get_lnames()) words += (words.empty() ? "--" : " --") + n;
      for (const std::string& n : o->get_snames()) words += (words.empty() ? "-" : " -") + n;
    }
    table += "  [\"" + path + "\"]=\"" + words + "\"\n";
    for (const CLI::App* s : visible_subcommands(a)) walk(*s, path + " " + s->get_name());
  };
  walk(app, "_");
  return "# bash completion for grainpress (made by `grainpress --completion bash`)\n"
         "declare -gA _grainpress_words=(\n" +
         table +
         ")\n"
         "_grainpress() {\n"
         "  local cur=${COMP_WORDS[COMP_CWORD]} path=_ i\n"
         "  for ((i = 1; i < COMP_CWORD; i++)); do\n"
         "    [[ -n ${_grainpress_words[\"$path ${COMP_WORDS[i]}\"]+x} ]] && path=\"$path ${COMP_WORDS[i]}\"\n"
         "  done\n"
         "  COMPREPLY=($(compgen -W \"${_grainpress_words[$path]}\" -- \"$cur\"))\n"
         "}\n"
         "complete -o default -F _grainpress grainpress\n";
}

}  // namespace gp::cli
