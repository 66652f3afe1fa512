// Fuzzes the .dmap loader: any byte string loads or throws diffeomap::Error; no crash, no huge
// allocation from a corrupt length (libFuzzer's -rss_limit_mb catches those).
//
// Every section carries a CRC-32, so almost every mutation of a payload is rejected by the
// checksum before the payload decoders see it. The input is therefore parsed twice: as it is, and
// with every checksum recomputed (section CRCs, then the table CRC) where the header and table are
// intact enough to locate them. The second parse reaches the decoders with mutated payloads: the
// case of a file written wrongly (or on purpose) with valid checksums.
#include <cstddef>
#include <cstdint>
#include <string>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"

namespace {

constexpr std::size_t kHeader = 24;  // magic, version, marker, section count, table CRC
constexpr std::size_t kEntry = 32;   // tag[8], offset u64, size u64, crc u32, reserved u32

std::uint64_t get_le(const std::string& s, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= std::uint64_t(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}

void put_u32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + i] = static_cast<char>((v >> (8 * i)) & 0xffu);
}

/// The input with every locatable checksum recomputed; false when nothing could be located.
bool with_valid_checksums(std::string& s) {
  if (s.size() < kHeader) return false;
  const std::uint64_t n = get_le(s, 16, 4);
  if (n == 0 || n > 64 || s.size() < kHeader + n * kEntry) return false;
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::size_t e = kHeader + i * kEntry;
    const std::uint64_t offset = get_le(s, e + 8, 8), size = get_le(s, e + 16, 8);
    if (offset <= s.size() && size <= s.size() - offset)
      put_u32(s, e + 24, diffeomap::formats::crc32(s.data() + offset, size));
  }
  put_u32(s, 20, diffeomap::formats::crc32(s.data() + kHeader, n * kEntry));
  return true;
}

void parse(const std::string& bytes) {
  try {
    (void)diffeomap::formats::parse_dmap(bytes, "fuzz.dmap");
  } catch (const diffeomap::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  parse(bytes);
  std::string fixed = bytes;
  if (with_valid_checksums(fixed) && fixed != bytes) parse(fixed);
  return 0;
}
