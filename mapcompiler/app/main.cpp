// mapcompiler: the offline half of Diffeomap. Environment → decomposition → φ tables → .dmap.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "commands.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "mapcompiler — compiles a polygon environment (search region with arbitrary, also concave,\n"
      "obstacles) into a .dmap transformation map for obstacle-aware multi-UAV search.\n"
      "Every error is one line on stderr and exit code 1 (diff: 2); no partial output is ever written.\n"
      "See docs/cli.md for the full contract."};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Show help for every subcommand");
  // What every map it writes records as its generator (searchsim's map cache compares the two).
  app.set_version_flag("--version", diffeomap::kCompilerGenerator, "Print the compiler's version (a map's generator) and exit");
  diffeomap::app::register_prepare(app);
  diffeomap::app::register_validate(app);
  diffeomap::app::register_decompose(app);
  diffeomap::app::register_render(app);
  diffeomap::app::register_diff(app);
  diffeomap::app::register_compile(app);
  diffeomap::app::register_inspect(app);
  diffeomap::app::register_check(app);
  diffeomap::app::register_query(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const diffeomap::app::ExitStatus& status) {
    diffeomap::app::end_progress_line();
    return status.code;
  } catch (const diffeomap::Error& e) {
    diffeomap::app::end_progress_line();
    std::cerr << "mapcompiler: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    diffeomap::app::end_progress_line();
    std::cerr << "mapcompiler: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
