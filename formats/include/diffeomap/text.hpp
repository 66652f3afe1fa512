#pragma once
/// @file text.hpp
/// printf-style formatting into a std::string of the length the text needs: no fixed-size
/// buffer, so a long path, scenario name or number is never cut off.

#include <cstdarg>
#include <cstdio>
#include <string>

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

}  // namespace diffeomap
