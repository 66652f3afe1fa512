#pragma once
/// @file text.hpp
/// printf-style formatting into a std::string of the length the text needs: no fixed-size
/// buffer, so a long path, scenario name or number is never cut off.

#include <cstdarg>
#include <cstdio>
#include <string>
#include <vector>

namespace diffeomap {

/// The text std::printf would print for `format` and the arguments, whole.
#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
inline std::string printf_string(const char* format, ...) {
  std::va_list args, again;
  va_start(args, format);
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, format, args);
  va_end(args);
  std::string out;
  if (n > 0) {
    out.resize(static_cast<std::size_t>(n));
    std::vsnprintf(out.data(), out.size() + 1, format, again);  // writes the '\0' at out[n]
  }
  va_end(again);
  return out;
}

/// How many places a message about several problems of one kind lists after its first line.
inline constexpr std::size_t kListedProblems = 10;

/// A message about several problems of one kind: `head` (the first line, which names the first
/// problem and its fix), then " (N KIND in all; the first K:)" and the first kListedProblems
/// `items`, one indented line each. With one item or none, `head` alone.
inline std::string with_listing(std::string head, const std::vector<std::string>& items, const std::string& kind) {
  if (items.size() <= 1) return head;
  const std::size_t listed = items.size() < kListedProblems ? items.size() : kListedProblems;
  head += " (" + std::to_string(items.size()) + " " + kind + " in all; the first " + std::to_string(listed) + ":)";
  for (std::size_t i = 0; i < listed; ++i) head += "\n  " + std::to_string(i + 1) + ". " + items[i];
  return head;
}

}  // namespace diffeomap
