#pragma once
/// @file io.hpp
/// Whole-file reads and atomic writes, shared by every reader and writer of on-disk formats and
/// by the command-line tools: no partial output file is ever left behind.

#include <string>

namespace diffeomap::formats {

/// Reads a whole file as bytes.
/// @param path file to read
/// @return its content
/// @throws diffeomap::Error "PATH: is a directory, not a file", "PATH: cannot open file" or
///         "PATH: read failed"
std::string read_file(const std::string& path);

/// Writes `content` to `path` atomically: a temporary file beside it (PATH.tmpPID), then rename.
/// On any failure the temporary file is removed and `path` is left as it was.
/// @throws diffeomap::Error naming the path when the file cannot be written or renamed
void write_file_atomically(const std::string& path, const std::string& content);

}  // namespace diffeomap::formats
