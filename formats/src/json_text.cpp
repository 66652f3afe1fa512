#include "json_text.hpp"

#include <cctype>
#include <fmt/format.h>

#include "diffeomap/error.hpp"

namespace diffeomap::formats::detail {

namespace {

using nlohmann::json;

/// The useful tail of a nlohmann-json message ("[json.exception...] parse error at line 1,
/// column 8: syntax error ... - invalid literal; last read: '[N'"), as " (invalid literal; ...)".
std::string json_error_detail(const std::string& what) {
  std::string d = what;
  if (auto k = d.find(" - "); k != std::string::npos) {
    d = d.substr(k + 3);
  } else if (auto c = d.find("] "); c != std::string::npos) {
    d = d.substr(c + 2);
  }
  // One printable line: line breaks become spaces, other control and non-ASCII bytes (the
  // parser quotes what it last read, e.g. an ill-formed UTF-8 byte) are written as \xNN.
  std::string line;
  for (const char ch : d) {
    const unsigned char b = static_cast<unsigned char>(ch);
    if (ch == '\n' || ch == '\r') line += ' ';
    else if (b < 0x20 || b >= 0x7f) line += fmt::format("\\x{:02X}", b);
    else line += ch;
  }
  return line.empty() ? std::string() : " (" + line + ")";
}

/// Byte offset of the overflowing number named in nlohmann's "number overflow parsing 'TOKEN'".
size_t overflow_byte(const std::string& text, const std::string& what) {
  const auto a = what.find('\'');
  const auto b = what.rfind('\'');
  if (a == std::string::npos || b <= a + 1) return 0;
  const std::string token = what.substr(a + 1, b - a - 1);
  auto is_num = [](char ch) {
    return std::isdigit(static_cast<unsigned char>(ch)) || ch == '.' || ch == 'e' || ch == 'E' ||
           ch == '+' || ch == '-';
  };
  for (size_t k = text.find(token); k != std::string::npos; k = text.find(token, k + 1)) {
    const bool left = k == 0 || !is_num(text[k - 1]);
    const bool right = k + token.size() >= text.size() || !is_num(text[k + token.size()]);
    if (left && right) return k;
  }
  return 0;
}

}  // namespace

json parse_json_text(const std::string& text, const std::string& file) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // Truncation is what the parser says, not a position test: trailing garbage at the very
    // end ("} x") also stops the parser at the last byte.
    if (std::string(e.what()).find("unexpected end of input") != std::string::npos)
      throw Error(file + ": byte " + std::to_string(e.byte) + ": truncated JSON (unexpected end of input)");
    throw Error(file + ": byte " + std::to_string(e.byte) + ": not valid JSON" + json_error_detail(e.what()));
  } catch (const json::out_of_range& e) {
    // nlohmann reports a number that overflows a double (e.g. 1e999) as out_of_range.406,
    // without a position: locate the offending token in the text ourselves.
    const std::string what = e.what();
    const auto a = what.find('\''), b = what.rfind('\'');
    const std::string token = a != std::string::npos && b > a ? what.substr(a, b - a + 1) : "";
    throw Error(file + ": byte " + std::to_string(overflow_byte(text, what)) + ": number " + token +
                " overflows a double");
  } catch (const json::exception& e) {
    throw Error(file + ": not valid JSON" + json_error_detail(e.what()));
  }
}

}  // namespace diffeomap::formats::detail
