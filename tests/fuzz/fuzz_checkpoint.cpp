// Fuzzes Swarm::restore: any payload, wrapped in an envelope with a valid checksum (so mutations
// reach the decoder instead of failing the FNV-1a check), restores or throws diffeomap::Error; no
// crash, no assertion, no huge allocation from a corrupt count (-rss_limit_mb catches those).
// The map is the 10 km identity square, whose fingerprint the seed corpus carries.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>

#include "diffeomap/error.hpp"
#include "diffeomap/runtime/swarm.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto map = std::make_shared<diffeomap::runtime::IdentityTransform>(
      diffeomap::runtime::IdentityTransform::square(10.0));
  const std::string payload(reinterpret_cast<const char*>(data), size);
  std::string file("DMCKPT01", 8);
  const std::uint32_t version = diffeomap::runtime::Swarm::kCheckpointVersion;  // the seeds' too
  const std::uint64_t n = payload.size(), sum = diffeomap::runtime::Swarm::checkpoint_checksum(payload);
  file.append(reinterpret_cast<const char*>(&version), sizeof version);
  file.append(reinterpret_cast<const char*>(&n), sizeof n);
  file.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  file += payload;
  std::istringstream in(file);
  try {
    const diffeomap::runtime::Swarm s = diffeomap::runtime::Swarm::restore(map, in);
    (void)s.steps();
  } catch (const diffeomap::Error&) {
  }
  return 0;
}
