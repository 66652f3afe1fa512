// citygen K SEED OUT.geojson: writes city::district(K, SEED), for compiling and searching a
// benchmark district with the command-line tools.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "city/city.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: citygen BUILDINGS SEED OUT.geojson\n");
    return 2;
  }
  const int buildings = std::atoi(argv[1]);
  if (buildings < 1) {
    std::fprintf(stderr, "citygen: BUILDINGS must be a positive integer, not '%s'\n", argv[1]);
    return 2;
  }
  const std::string out = argv[3], tmp = out + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << city::district_geojson(buildings, std::strtoull(argv[2], nullptr, 10));
    if (!f) {
      std::fprintf(stderr, "citygen: %s: cannot write\n", tmp.c_str());
      return 1;
    }
  }
  if (std::rename(tmp.c_str(), out.c_str()) != 0) {
    std::fprintf(stderr, "citygen: %s: cannot rename into place\n", out.c_str());
    return 1;
  }
  return 0;
}
