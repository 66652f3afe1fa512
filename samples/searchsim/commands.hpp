#pragma once
/// @file commands.hpp
/// The command lines of `bench`, `merge`, `study` and `job` (CLI11), kept out of main.cpp.

#include <CLI/CLI.hpp>

namespace searchsim {

/// Adds the subcommands bench, merge, study and job to the app; their options live as long as
/// the program (the callbacks run during app.parse).
void add_bench_commands(CLI::App& app);

}  // namespace searchsim
