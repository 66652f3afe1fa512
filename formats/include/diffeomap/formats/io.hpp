#pragma once
/// @file io.hpp
/// Whole-file reads and atomic writes, shared by every reader and writer of on-disk formats and
/// by the command-line tools: no partial output file is ever left behind.

#include <cstdint>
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

/// 64-bit FNV-1a of a byte string: the checksum of checkpoints and the content hash of files.
std::uint64_t fnv1a64(const std::string& bytes);

/// The content hash of a file's bytes as a map stores it (DmapFile::source_hash):
/// "fnv1a64:" and 16 lower-case hex digits. For cache keys, not for security.
std::string content_hash(const std::string& bytes);

}  // namespace diffeomap::formats
