#pragma once
/// @file cli_run.hpp
/// Shared test helpers for running a command-line tool (mapcompiler, searchsim) with its output
/// captured, for the "exit code, one line on stderr, nothing written" contract.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace diffeomap::test {

/// The whole content of a file ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// What a command did: exit code (−1 when it did not exit normally), stdout, stderr.
struct Run {
  int code = -1;
  std::string out, err;
};

/// Runs `'binary' args` through the shell, stdout into `out` and stderr into `err` (files), and
/// returns the exit code with both texts. `args` is passed as written (quote paths yourself).
inline Run run_captured(const std::string& binary, const std::string& args,
                        const std::filesystem::path& out, const std::filesystem::path& err) {
  const std::string cmd =
      "'" + binary + "' " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

/// run_captured with stdout.txt and stderr.txt in the directory `scratch`.
inline Run run_captured(const std::string& binary, const std::string& args,
                        const std::filesystem::path& scratch) {
  return run_captured(binary, args, scratch / "stdout.txt", scratch / "stderr.txt");
}

}  // namespace diffeomap::test
