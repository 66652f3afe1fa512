// Height tag values as OSM and Overture write them: "12", "12 m", "40'", "12'6\"", "12;15".
#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <string>

#include "diffeomap/mapcompiler/prepare.hpp"

namespace diffeomap::mapcompiler {
namespace {

constexpr double kMetresPerFoot = 0.3048;
constexpr double kMetresPerInch = 0.0254;

std::string trimmed(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

/// Reads a number at the start of s (a decimal comma accepted); npos-safe. @return chars used
size_t read_number(const std::string& s, double& out) {
  std::string digits;
  size_t i = 0;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) digits += s[i++];
  bool seen_digit = false, seen_point = false;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    if (std::isdigit(static_cast<unsigned char>(c))) {
      digits += c;
      seen_digit = true;
    } else if ((c == '.' || c == ',') && !seen_point) {
      digits += '.';
      seen_point = true;
    } else {
      break;
    }
  }
  if (!seen_digit) return 0;
  out = std::strtod(digits.c_str(), nullptr);
  return i;
}

/// One value (no ';'): a number with an optional unit, or feet and inches.
ParsedHeight parse_one(const std::string& raw) {
  const std::string s = trimmed(raw);
  double value = 0.0;
  const size_t used = read_number(s, value);
  if (used == 0) return {std::nullopt, "not a number"};
  std::string unit = trimmed(s.substr(used));
  std::transform(unit.begin(), unit.end(), unit.begin(), [](unsigned char c) { return std::tolower(c); });
  double metres = 0.0;
  if (unit.empty() || unit == "m" || unit == "meter" || unit == "meters" || unit == "metre" || unit == "metres") {
    metres = value;
  } else if (unit == "ft" || unit == "feet" || unit == "foot" || unit == "'" || unit == "\u2032") {
    metres = value * kMetresPerFoot;
  } else if (unit[0] == '\'' || unit.rfind("\u2032", 0) == 0) {  // 12'6" or 12′6″
    const std::string rest = trimmed(unit.substr(unit[0] == '\'' ? 1 : std::string("\u2032").size()));
    double inches = 0.0;
    const size_t n = read_number(rest, inches);
    const std::string tail = n ? trimmed(rest.substr(n)) : rest;
    if (n == 0 || !(tail == "\"" || tail == "\u2033" || tail == "in")) return {std::nullopt, "not a height"};
    metres = value * kMetresPerFoot + inches * kMetresPerInch;
  } else {
    return {std::nullopt, "unknown unit \"" + unit + "\""};
  }
  if (metres < 0.0) return {std::nullopt, "negative"};
  return {metres, ""};
}

}  // namespace

ParsedHeight parse_height(const std::string& value) {
  ParsedHeight best{std::nullopt, ""};
  size_t start = 0;
  while (start <= value.size()) {
    const size_t end = std::min(value.find(';', start), value.size());
    const ParsedHeight one = parse_one(value.substr(start, end - start));
    if (!one.metres) return one;  // one bad value makes the whole tag bad: never silently zero
    if (!best.metres || *one.metres > *best.metres) best = one;
    start = end + 1;
  }
  return best;
}

}  // namespace diffeomap::mapcompiler
