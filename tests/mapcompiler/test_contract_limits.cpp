// The limits table of docs/transformation.md §5 states the contract limits that `check` measures
// against: it must say what diffeomap/contract.hpp holds. Reads the Markdown table; no map built.
#include <catch2/catch.hpp>

#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "diffeomap/contract.hpp"
#include "diffeomap/version.hpp"

namespace {

namespace contract = diffeomap::contract;

/// The rows of the first table after the heading that starts with `heading`: cells, trimmed.
std::vector<std::vector<std::string>> table_after(const std::string& path, const std::string& heading) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::vector<std::vector<std::string>> rows;
  std::string line;
  bool in_section = false;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) {
      if (in_section && !rows.empty()) break;
      in_section = line.rfind(heading, 0) == 0;
      continue;
    }
    if (!in_section) continue;
    if (line.rfind("|", 0) != 0) {
      if (!rows.empty()) break;
      continue;
    }
    if (line.rfind("|---", 0) == 0) continue;
    std::vector<std::string> cells;
    // split on '|' not preceded by a backslash (escaped pipes stand for |x| in formulas)
    std::string cell;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '|' && line[i - 1] != '\\') {
        const auto b = cell.find_first_not_of(' '), e = cell.find_last_not_of(' ');
        cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
        cell.clear();
      } else {
        cell += line[i];
      }
    }
    rows.push_back(cells);
  }
  return rows;
}

/// The last number written in `text` (1e-10, 0.5, 50), as a double; NaN when there is none.
double last_number(const std::string& text) {
  static const std::regex number(R"((\d+(\.\d+)?(e-?\d+)?))");
  double value = std::numeric_limits<double>::quiet_NaN();
  for (auto it = std::sregex_iterator(text.begin(), text.end(), number); it != std::sregex_iterator(); ++it)
    value = std::stod(it->str());
  return value;
}

/// The number written just before `suffix` in `text` ("1e-9" before "·diam, or"); NaN when absent.
double number_before(const std::string& text, const std::string& suffix) {
  const auto at = text.find(suffix);
  if (at == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
  return last_number(text.substr(0, at));
}

}  // namespace

TEST_CASE("contract limits: docs/transformation.md's table says what contract.hpp holds", "[contract]") {
  const auto rows = table_after(std::string(DIFFEOMAP_SOURCE_DIR) + "/docs/transformation.md", "## 5. The contract");
  REQUIRE(rows.size() >= 13);
  // item text (first cell) → the limit (last cell); each prefix names one row
  std::map<std::string, std::pair<std::string, std::string>> by_item;
  for (const auto& r : rows) {
    REQUIRE(r.size() == 4);
    by_item[r.front()] = {r.front(), r.back()};
  }
  auto row = [&](const std::string& prefix) {
    std::vector<std::pair<std::string, std::string>> found;
    for (const auto& [item, v] : by_item)
      if (item.rfind(prefix, 0) == 0) found.push_back(v);
    INFO("row starting with '" << prefix << "'");
    REQUIRE(found.size() == 1);
    return found.front();
  };

  const auto backward = row("2.backward");
  CHECK(last_number(backward.second) == contract::kBackwardLimit);
  CHECK(number_before(backward.first, "·diam from K") == contract::kBackwardMinDistance);

  const auto forward = row("2.forward");
  CHECK(last_number(forward.second) == 1.0);  // the reported value is the error over its bound
  CHECK(number_before(forward.first, "·diam, or") == contract::kForwardLimit);
  CHECK(number_before(forward.first, "·dist(p, ∂F)") == contract::kForwardNearFraction);
  CHECK(number_before(forward.first, "·diam of ∂F") == contract::kForwardFarDistance);

  CHECK(last_number(row("3 table vs exact, max").second) == contract::kTableMaxError);
  CHECK(last_number(row("3 table vs exact, p99").second) == contract::kTableP99Error);
  CHECK(last_number(row("4 J vs central differences").second) == contract::kJacobianRelError);
  CHECK(last_number(row("5 continuity").second) == contract::kContinuityRatio);
  CHECK(last_number(row("6 ∫").second) == contract::kAreaRelError);
  CHECK(last_number(row("6 resampling weights").second) == contract::kResampleAreaRelError);
  CHECK(last_number(row("7 identity").second) == contract::kBoundaryIdentity);
  CHECK(last_number(row("8 cond").second) == contract::kConditionP99Aim);
  // the counts: nothing may fail
  for (const char* count : {"1 containment", "4 det J", "6 points of conv(Q)"}) CHECK(last_number(row(count).second) == 0.0);
}

TEST_CASE("version: version.hpp says what CMakeLists.txt's project() says", "[contract][version]") {
  // A map cache trusts maps of the same generator (version.hpp): the version must be the one the
  // build and the Python package carry (setup.py reads project()).
  std::ifstream in(std::string(DIFFEOMAP_SOURCE_DIR) + "/CMakeLists.txt");
  std::stringstream text;
  text << in.rdbuf();
  std::smatch m;
  const std::string cmake = text.str();
  REQUIRE(std::regex_search(cmake, m, std::regex(R"(project\(diffeomap VERSION ([0-9.]+))")));
  CHECK(m[1].str() == diffeomap::kVersion);
  CHECK(std::string(diffeomap::kCompilerGenerator) == std::string("diffeomap mapcompiler ") + diffeomap::kVersion);
}
