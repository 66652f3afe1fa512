// WKT environment files (POLYGON, MULTIPOLYGON; ISO Z/M tags), read by a small recursive-descent
// reader.
#include <cctype>
#include <cstdlib>
#include <string>
#include <vector>

#include "diffeomap/error.hpp"
#include "environment_readers.hpp"

namespace diffeomap::formats::detail {

namespace {

struct WktReader {
  std::string path;
  const std::string& s;
  size_t pos = 0;
  int dims = 0;  ///< ordinates per position: fixed by a Z/M/ZM tag or by the first position

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(path + ": byte " + std::to_string(pos) + ": " + what);
  }
  void skip() {
    while (pos < s.size() && std::isspace(static_cast<unsigned char>(s[pos]))) ++pos;
  }
  bool eat(char c) {
    skip();
    if (pos < s.size() && s[pos] == c) {
      ++pos;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!eat(c)) {
      if (pos >= s.size()) fail(std::string("truncated WKT: expected '") + c + "'");
      fail(std::string("expected '") + c + "', found '" + s[pos] + "'");
    }
  }
  std::string word() {
    skip();
    size_t b = pos;
    while (pos < s.size() && std::isalpha(static_cast<unsigned char>(s[pos]))) ++pos;
    std::string w = s.substr(b, pos - b);
    for (auto& ch : w) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    return w;
  }
  double number(const SourceRing& r, size_t v) {
    skip();
    const size_t b = pos;
    while (pos < s.size() && !std::isspace(static_cast<unsigned char>(s[pos])) && s[pos] != ',' &&
           s[pos] != ')' && s[pos] != '(') {
      ++pos;
    }
    const std::string tok = s.substr(b, pos - b);
    if (tok.empty()) {
      pos = b;
      if (pos >= s.size()) fail("truncated WKT in " + r.where() + " vertex " + std::to_string(v));
      fail(r.where() + " vertex " + std::to_string(v) + ": coordinate is not a number");
    }
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end != tok.c_str() + tok.size()) {
      pos = b;
      fail(r.where() + " vertex " + std::to_string(v) + ": coordinate \"" + tok +
           "\" is not a number");
    }
    return x;
  }
  SourceRing ring(int polygon, int index) {
    SourceRing r;
    r.polygon = polygon;
    r.ring = index;
    expect('(');
    size_t v = 0;
    do {
      skip();
      const size_t start = pos;
      const double x = number(r, v);
      const double y = number(r, v);
      skip();
      // Z / M ordinates are read and ignored, but every position must have the same number of
      // ordinates: otherwise a missing comma ("10 0 10 10") would silently merge two vertices.
      int n = 2;
      while (pos < s.size() && s[pos] != ',' && s[pos] != ')') {
        number(r, v);
        ++n;
        skip();
      }
      if (dims == 0) dims = n;
      if (n > 4 || n != dims) {
        pos = start;
        fail(r.where() + " vertex " + std::to_string(v) + ": position has " + std::to_string(n) +
             " ordinates but " + (n > 4 ? std::string("at most 4 (x y z m) are allowed")
                                        : "the geometry's positions have " + std::to_string(dims)) +
             " (missing comma?)");
      }
      check_vertex(path, r, v, x, y);
      r.points.emplace_back(x, y);
      ++v;
    } while (eat(','));
    expect(')');
    finish_ring(path, r);
    return r;
  }
  std::vector<SourceRing> polygon(int polygon_index) {
    std::vector<SourceRing> rings;
    expect('(');
    int k = 0;
    do {
      rings.push_back(ring(polygon_index, k++));
    } while (eat(','));
    expect(')');
    return rings;
  }
  RawEnvironment read() {
    RawEnvironment env;
    env.path = path;
    const size_t type_pos = pos;
    const std::string type = word();
    if (type == "POLYGON" || type == "MULTIPOLYGON") {
      // Optional dimension tag (ISO WKT): POLYGON Z ((...)), POLYGON M, POLYGON ZM.
      skip();
      const size_t tag_pos = pos;
      const std::string tag = word();
      if (tag == "Z" || tag == "M") {
        dims = 3;
      } else if (tag == "ZM") {
        dims = 4;
      } else if (tag == "EMPTY") {
        pos = tag_pos;
        fail("empty geometry (" + type + " EMPTY); the region needs a ring");
      } else if (!tag.empty()) {
        pos = tag_pos;
        fail("unexpected \"" + tag + "\" after " + type + " (expected '(' or Z, M, ZM)");
      }
    }
    std::vector<std::vector<SourceRing>> polys;
    if (type == "POLYGON") {
      polys.push_back(polygon(0));
    } else if (type == "MULTIPOLYGON") {
      expect('(');
      int k = 0;
      do {
        polys.push_back(polygon(k++));
      } while (eat(','));
      expect(')');
    } else {
      pos = type_pos;
      fail("wrong geometry type \"" + type + "\" (expected POLYGON or MULTIPOLYGON)");
    }
    skip();
    if (pos < s.size()) fail("unexpected text after the geometry");
    bool first = true;
    for (auto& poly : polys) {
      for (auto& r : poly) {
        if (first) {
          env.region = r;
          first = false;
        } else {
          env.obstacles.push_back(r);
        }
      }
    }
    return env;
  }
};

/// The geometry keywords of WKT (ISO 13249-3 / OGC simple features). A text that opens with one
/// (any case) is WKT; the reader then accepts POLYGON and MULTIPOLYGON and names any other type.
constexpr const char* kWktKeywords[] = {
    "POINT", "LINESTRING", "POLYGON", "MULTIPOINT", "MULTILINESTRING", "MULTIPOLYGON", "GEOMETRYCOLLECTION",
    "CIRCULARSTRING", "COMPOUNDCURVE", "CURVEPOLYGON", "MULTICURVE", "MULTISURFACE", "POLYHEDRALSURFACE",
    "TIN", "TRIANGLE",
};

bool recognises_wkt(const std::string& text, std::size_t first) {
  std::size_t end = first;
  while (end < text.size() && std::isalpha(static_cast<unsigned char>(text[end]))) ++end;
  std::string word = text.substr(first, end - first);
  for (auto& ch : word) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  for (const char* keyword : kWktKeywords)
    if (word == keyword) return true;
  return false;
}

RawEnvironment read_wkt(const std::string& text, std::size_t first, const std::string& path) {
  WktReader reader{path, text, first, 0};
  return reader.read();
}

}  // namespace

const EnvironmentReader kWktReader{recognises_wkt, read_wkt};

}  // namespace diffeomap::formats::detail
