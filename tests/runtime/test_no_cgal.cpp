// The runtime must never use CGAL (licence and embedding): not in its sources, not in its
// headers, not in its link interface. The test itself links only diffeomap::runtime.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "diffeomap/runtime/swarm.hpp"

namespace fs = std::filesystem;

TEST_CASE("runtime sources and headers never mention CGAL, GDAL or GEOS", "[runtime][no_cgal]") {
  const fs::path root = fs::path(DIFFEOMAP_SOURCE_DIR) / "runtime";
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = entry.path().extension().string();
    if (ext != ".hpp" && ext != ".cpp" && ext != ".h" && ext != ".txt" && ext != ".cmake") continue;
    std::ifstream in(entry.path());
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    INFO(entry.path().string());
    // Any use of CGAL needs one of these; comments saying "no CGAL" are fine.
    CHECK(text.find("<CGAL/") == std::string::npos);
    CHECK(text.find("\"CGAL/") == std::string::npos);
    CHECK(text.find("CGAL::") == std::string::npos);
    CHECK(text.find("find_package(CGAL") == std::string::npos);
    CHECK(text.find("mapcompiler/") == std::string::npos);
    // Nor GDAL, GEOS or yaml-cpp, which only `mapcompiler prepare` uses.
    for (const char* needle : {"<gdal", "<ogr", "<cpl_", "geos_c.h", "<geos/", "find_package(GDAL",
                               "find_package(GEOS", "yaml-cpp", "GDAL::", "GEOS::"})
      CHECK(text.find(needle) == std::string::npos);
    ++files;
  }
  CHECK(files >= 8);
}

TEST_CASE("runtime link interface has no CGAL, GDAL or GEOS", "[runtime][no_cgal]") {
  std::ifstream in(DIFFEOMAP_RUNTIME_LINK_FILE);
  REQUIRE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string libs = ss.str();
  CHECK(libs.find("Eigen3::Eigen") != std::string::npos);  // the file really lists the libraries
  INFO(libs);
  CHECK(libs.find("CGAL") == std::string::npos);
  CHECK(libs.find("gmp") == std::string::npos);
  CHECK(libs.find("mapcompiler") == std::string::npos);
  for (const char* lib : {"GDAL", "gdal", "GEOS", "geos", "yaml"}) CHECK(libs.find(lib) == std::string::npos);
  // This executable links the runtime alone, so any CGAL symbol would have failed the link.
  auto t = diffeomap::runtime::IdentityTransform::square(1.0);
  CHECK(t.phi({0.5, 0.5}).has_value());
}
