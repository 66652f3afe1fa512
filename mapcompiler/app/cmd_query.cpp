// `mapcompiler query OUT.dmap --fn phi|phi-inv|jacobian [--exact]`: stdin "x y" → stdout.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>

#include "commands.hpp"
#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/mapcompiler/tabulate.hpp"

namespace diffeomap::app {
namespace {

struct QueryCmd {
  std::string input, fn;
  bool exact = false;
  bool lonlat = false;  ///< geographic map: φ's input and φ⁻¹'s output are lon/lat
};

void run_query(const QueryCmd& o) {
  const formats::DmapFile m = formats::read_dmap(o.input);
  const mapcompiler::MapEvaluator ev(m);
  if (o.lonlat && !m.geo) throw Error(o.input + ": --lonlat needs a geographic map; this one is planar (units " +
                                      formats::to_string(m.units) + ")");
  std::string line;
  long lineno = 0;
  std::ios::sync_with_stdio(false);
  while (std::getline(std::cin, line)) {
    ++lineno;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    // strtod accepts "nan" and "inf" too, so that query outputs can be fed back in
    const char* c = line.c_str();
    char* end = nullptr;
    const double x = std::strtod(c, &end);
    const bool ok_x = end != c;
    const char* c2 = end;
    const double y = ok_x ? std::strtod(c2, &end) : 0.0;
    const bool ok_y = ok_x && end != c2;
    while (ok_y && (*end == ' ' || *end == '\t' || *end == '\r')) ++end;
    if (!ok_y || *end != '\0') {
      throw Error("stdin: line " + std::to_string(lineno) + ": expected two numbers \"x y\", got \"" + line + "\"");
    }
    // --lonlat: "lon lat" in for φ and Jφ (projected to the map's local metres); φ⁻¹'s
    // preimage back out as "lon lat". φ's image lies in the transformed domain, not a place:
    // it stays metric, and so do the Jacobians.
    const bool lonlat_in = o.lonlat && o.fn != "phi-inv";
    const Point2 p = lonlat_in ? m.geo->to_local({x, y}) : Point2(x, y);
    if (o.lonlat && o.fn == "phi-inv") {
      const auto q = ev.phi_inv(p, o.exact);
      if (q) {
        const formats::LonLat g = m.geo->to_lonlat(*q);
        std::printf("%.17g %.17g\n", g.lon_deg, g.lat_deg);
      } else {
        std::printf("nan nan\n");
      }
    } else if (o.fn == "jacobian") {
      const auto J = ev.jacobian(p, o.exact);
      if (J) std::printf("%.17g %.17g %.17g %.17g\n", (*J)(0, 0), (*J)(0, 1), (*J)(1, 0), (*J)(1, 1));
      else std::printf("nan nan nan nan\n");
    } else {
      const auto q = o.fn == "phi" ? ev.phi(p, o.exact) : ev.phi_inv(p, o.exact);
      if (q) std::printf("%.17g %.17g\n", q->x(), q->y());
      else std::printf("nan nan\n");
    }
  }
  std::fflush(stdout);
}

}  // namespace

void register_query(CLI::App& app) {
  auto o = std::make_shared<QueryCmd>();
  CLI::App* sub = app.add_subcommand(
      "query",
      "Evaluate a compiled map on points read from stdin, one \"x y\" per line (blank lines and\n"
      "# comments are skipped). Prints \"u v\" for phi and phi-inv, \"j00 j01 j10 j11\" for the\n"
      "Jacobian of phi. From the tables through the runtime's lookup (runtime::Map, as Python's\n"
      "Map and every embedder read them: exact evaluation where the table is not trusted) unless\n"
      "--exact.\n"
      "A point outside the function's domain (F for phi and jacobian, conv(Q) minus K for\n"
      "phi-inv) prints nans and the run goes on.");
  sub->add_option("DMAP", o->input, "compiled map (.dmap)")->required()->check(CLI::ExistingFile);
  sub->add_option("--fn", o->fn, "phi | phi-inv | jacobian")
      ->required()
      ->check(CLI::IsMember({"phi", "phi-inv", "jacobian"}));
  sub->add_flag("--exact", o->exact, "evaluate the elementary maps instead of the tables");
  sub->add_flag("--lonlat", o->lonlat,
                "geographic map: read \"lon lat\" for phi and jacobian, print \"lon lat\" for phi-inv\n"
                "(phi's image and the Jacobians stay in the local metric frame)");
  sub->callback([o]() { run_query(*o); });
}

}  // namespace diffeomap::app
