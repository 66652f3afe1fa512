#pragma once
/// @file cli_run.hpp
/// Shared test helpers for running a command-line tool (mapcompiler, searchsim) with its output
/// captured, for the "exit code, one line on stderr, nothing written" contract.

#include <cstdlib>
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

/// `text` as one word for /bin/sh: in single quotes, a single quote in it as '\''. Quote every
/// path that goes into a command line with it: a checkout below a folder with a space (or any
/// other character the shell reads) must work too (issue 18).
inline std::string quoted(const std::string& text) {
  std::string q = "'";
  for (const char c : text) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
inline std::string quoted(const std::filesystem::path& path) { return quoted(path.string()); }
inline std::string quoted(const char* text) { return quoted(std::string(text)); }

/// What a command did: exit code (−1 when it did not exit normally), stdout, stderr.
struct Run {
  int code = -1;
  std::string out, err;
};

/// Runs `binary args` through the shell, stdout into `out` and stderr into `err` (files), and
/// returns the exit code with both texts. `args` is passed as written (quote paths with quoted()).
inline Run run_captured(const std::string& binary, const std::string& args,
                        const std::filesystem::path& out, const std::filesystem::path& err) {
  const std::string cmd = quoted(binary) + " " + args + " >" + quoted(out) + " 2>" + quoted(err);
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

/// run_captured with stdout.txt and stderr.txt in the directory `scratch`.
inline Run run_captured(const std::string& binary, const std::string& args,
                        const std::filesystem::path& scratch) {
  return run_captured(binary, args, scratch / "stdout.txt", scratch / "stderr.txt");
}

}  // namespace diffeomap::test
