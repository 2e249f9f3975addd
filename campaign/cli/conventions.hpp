#pragma once
// Conventions shared by every subcommand (issue 23, item 8), wired by main.cpp:
//  - `--help` shows every option's default (CLI11 captures each option's
//    initial value when it is added: set before the subcommands are added,
//    they inherit it). An option whose default is computed at run time
//    (threads: 0 = all cores) says so in its description, "(default: ...)",
//    and shows no captured value beside it.
//  - A usage error exits 2 and names its cause: an unknown subcommand or
//    option, or an unexpected argument, before CLI11's own message (which
//    for a misspelt subcommand says only "A subcommand is required" and for
//    a misspelt option names a required one instead). A command that needs
//    a subcommand and got none (`grainpress`, `grainpress build`) says so
//    and prints its usage and subcommands, on stderr.
//  - `--help-all` prints the help of the command and of every subcommand,
//    nested ones too (the man page is made from it by help2man at build
//    time: cmake/manpage.cmake); `--completion bash` prints a bash
//    completion script made from the same definition (subcommands and
//    options at every level), so neither can drift from the options.
#include <CLI/CLI.hpp>

#include <string>

namespace gp::cli {

// Call before any subcommand is added.
void setup_conventions(CLI::App& app);

// The exit status for a ParseError of `app.parse`: 0 for --help (printed
// by CLI11), else 2 after printing the cause to stderr.
int exit_usage(CLI::App& app, const CLI::ParseError& e);

// The cause of a usage error as one line ("unknown subcommand 'x' (expected
// one of ...)"), or empty if CLI11's message is the best there is.
std::string usage_cause(CLI::App& app);

// The help of `app` and of every subcommand, nested ones too.
std::string help_all(const CLI::App& app);

// A bash completion script for the command `app` defines.
std::string bash_completion(const CLI::App& app);

}  // namespace gp::cli
