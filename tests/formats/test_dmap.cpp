// Tests of the .dmap file format: round trip, version and damage detection, golden file.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <random>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/dmap.hpp"
#include "diffeomap/formats/io.hpp"
#include "../common/test_output.hpp"

using namespace diffeomap;
using namespace diffeomap::formats;

namespace {

DmapFile small_map() {
  DmapFile m;
  m.units = Units::km;
  m.source = "unit-test.geojson";
  m.generator = "test";
  m.region = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  m.hull = m.region;
  m.obstacles = {{{3, 3}, {7, 3}, {7, 7}, {3, 7}}};
  m.collapse_points = {{5, 5}};
  CellRecord c;
  c.ring = m.region;
  c.situation = 1;
  c.polygon = 0;
  c.piece = 0;
  m.cells.push_back(c);
  MapStep s;
  s.kind = StepKind::point_collapse;
  s.centre = {5, 5};
  s.cell = m.region;
  s.piece = m.obstacles[0];
  s.obstacle = 0;
  s.piece_index = 0;
  s.situation = 1;
  m.steps.push_back(s);
  m.decompositions.push_back({false, 0, "triangulation"});
  auto fill = [](GridSpec& g, int n) {
    g.origin = {0, 0};
    g.spacing = {10.0 / (n - 1), 10.0 / (n - 1)};
    g.size = Size2(n, n);
  };
  fill(m.phi.grid, 5);
  fill(m.phi_inv.grid, 5);
  fill(m.resample.grid, 4);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0, 10);
  for (std::size_t i = 0; i < 25; ++i) {
    m.phi.u.push_back(U(rng));
    m.phi.v.push_back(U(rng));
    for (int k = 0; k < 4; ++k) m.phi.jacobian.push_back(static_cast<float>(U(rng)));
    m.phi.flags.push_back(static_cast<std::uint8_t>(i % 17));
    m.phi_inv.x.push_back(U(rng));
    m.phi_inv.y.push_back(U(rng));
    m.phi_inv.det.push_back(static_cast<float>(U(rng)));
    m.phi_inv.flags.push_back(static_cast<std::uint8_t>(i % 5));
  }
  for (std::size_t i = 0; i < 16; ++i) {
    m.resample.x.push_back(U(rng));
    m.resample.y.push_back(U(rng));
    m.resample.weight.push_back(U(rng));
  }
  m.stats.diameter = std::sqrt(200.0);
  m.stats.area_free = 84.0;
  m.stats.grid_n = 5;
  return m;
}

/// The .dmap `bytes` rebuilt with its sections in their order, each payload replaced by
/// `payloads[tag]` when given there and dropped when that is nullopt (a crafted file: its
/// checksums are valid, so only the decoding can refuse it). Layout as in docs/dmap-format.md.
std::string rebuilt(const std::string& bytes,
                    const std::map<std::string, std::optional<std::string>>& payloads) {
  std::vector<std::pair<std::string, std::string>> kept;
  for (const auto& s : dmap_sections(bytes, "in.dmap")) {
    const auto it = payloads.find(s.tag);
    if (it == payloads.end()) kept.emplace_back(s.tag, bytes.substr(s.offset, s.size));
    else if (it->second) kept.emplace_back(s.tag, *it->second);
  }
  const auto put = [](std::string& out, std::size_t at, std::uint64_t v, int width) {
    for (int i = 0; i < width; ++i) out[at + i] = static_cast<char>((v >> (8 * i)) & 0xff);
  };
  constexpr std::size_t kHeader = 24, kEntry = 32;
  std::string out = bytes.substr(0, kHeader);
  out.resize(kHeader + kEntry * kept.size(), '\0');
  put(out, 16, kept.size(), 4);
  for (std::size_t i = 0; i < kept.size(); ++i) {
    out.resize((out.size() + 7) & ~std::size_t{7}, '\0');
    const std::size_t entry = kHeader + i * kEntry;
    std::copy(kept[i].first.begin(), kept[i].first.end(), out.begin() + static_cast<std::ptrdiff_t>(entry));
    put(out, entry + 8, out.size(), 8);
    put(out, entry + 16, kept[i].second.size(), 8);
    put(out, entry + 24, crc32(kept[i].second.data(), kept[i].second.size()), 4);
    out += kept[i].second;
  }
  put(out, 20, crc32(out.data() + kHeader, kEntry * kept.size()), 4);
  return out;
}

/// The payload of section `tag` in `bytes`.
std::string payload_of(const std::string& bytes, const std::string& tag) {
  for (const auto& s : dmap_sections(bytes, "in.dmap"))
    if (s.tag == tag) return bytes.substr(s.offset, s.size);
  FAIL("no section " << tag);
  return "";
}

std::string message_of(const std::string& bytes) {
  try {
    parse_dmap(bytes, "t.dmap");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("dmap round trip preserves every field", "[dmap]") {
  const DmapFile m = small_map();
  const std::string bytes = serialize_dmap(m);
  const DmapFile r = parse_dmap(bytes, "t.dmap");
  CHECK(r.version == kDmapFormatVersion);
  CHECK(r.source == m.source);
  CHECK(r.region == m.region);
  CHECK(r.obstacles == m.obstacles);
  CHECK(r.collapse_points == m.collapse_points);
  REQUIRE(r.steps.size() == 1);
  CHECK(r.steps[0].kind == StepKind::point_collapse);
  CHECK(r.steps[0].piece == m.steps[0].piece);
  CHECK(r.cells.size() == 1);
  CHECK(r.phi.u == m.phi.u);
  CHECK(r.phi.jacobian == m.phi.jacobian);
  CHECK(r.phi.flags == m.phi.flags);
  CHECK(r.phi_inv.det == m.phi_inv.det);
  CHECK(r.resample.weight == m.resample.weight);
  CHECK(r.stats.area_free == m.stats.area_free);
  CHECK((r.phi.grid.size == m.phi.grid.size).all());
  REQUIRE(r.decompositions.size() == 1);
  CHECK(r.decompositions[0].method == "triangulation");
  CHECK(r.decompositions[0].polygon == 0);
  CHECK_FALSE(r.decompositions[0].bay);
  // Serialising again gives the same bytes (deterministic writer).
  CHECK(serialize_dmap(r) == bytes);
}

TEST_CASE("dmap rejects another format version with a clear message", "[dmap]") {
  std::string bytes = serialize_dmap(small_map());
  bytes[8] = static_cast<char>(kDmapFormatVersion + 1);  // version field, little-endian: one beyond ours
  const std::string msg = message_of(bytes);
  CHECK(msg.find("format version " + std::to_string(kDmapFormatVersion + 1)) != std::string::npos);
  CHECK(msg.find("versions 1 to " + std::to_string(kDmapFormatVersion)) != std::string::npos);
  CHECK(msg.find("byte 8") != std::string::npos);
}

TEST_CASE("dmap rejects bad magic and endianness", "[dmap]") {
  std::string bytes = serialize_dmap(small_map());
  std::string b1 = bytes;
  b1[0] = 'X';
  CHECK(message_of(b1).find("magic") != std::string::npos);
  std::string b2 = bytes;
  std::swap(b2[12], b2[15]);
  std::swap(b2[13], b2[14]);
  CHECK(message_of(b2).find("endianness") != std::string::npos);
}

TEST_CASE("dmap detects every truncation", "[dmap]") {
  const std::string bytes = serialize_dmap(small_map());
  for (std::size_t len = 0; len < bytes.size(); len += 7) {
    const std::string msg = message_of(bytes.substr(0, len));
    INFO("length " << len);
    CHECK(!msg.empty());
    CHECK(msg.find("byte ") != std::string::npos);
  }
}

TEST_CASE("dmap detects bit flips anywhere", "[dmap]") {
  const std::string bytes = serialize_dmap(small_map());
  const std::vector<DmapSection> secs = dmap_sections(bytes, "t.dmap");
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::size_t> pos(0, bytes.size() - 1);
  std::uniform_int_distribution<int> bit(0, 7);
  int detected = 0, harmless = 0;
  for (int t = 0; t < 300; ++t) {
    std::string b = bytes;
    const std::size_t at = pos(rng);
    b[at] = static_cast<char>(b[at] ^ (1 << bit(rng)));
    const std::string msg = message_of(b);
    if (!msg.empty()) {
      ++detected;
    } else {
      ++harmless;  // only padding bytes and the reserved words may flip unnoticed
      INFO("undetected flip at byte " << at);
      bool in_payload = false;
      for (const auto& s : secs) in_payload |= at >= s.offset && at < s.offset + s.size;
      const bool reserved = at >= 24 && at < 24 + 32 * secs.size() && (at - 24) % 32 >= 28;
      CHECK((reserved || (!in_payload && at >= 24 + 32 * secs.size())));
    }
  }
  CHECK(detected > 250);
}

TEST_CASE("dmap never allocates from a corrupt length", "[dmap]") {
  // A payload whose vector length claims 2^60 elements, with a valid CRC: must fail cleanly.
  DmapFile m = small_map();
  std::string bytes = serialize_dmap(m);
  const std::vector<DmapSection> secs = dmap_sections(bytes, "t.dmap");
  const DmapSection* phi = nullptr;
  for (const auto& s : secs)
    if (s.tag == "PHI") phi = &s;
  REQUIRE(phi != nullptr);
  // PHI payload: origin (16) spacing (16) size (8) then the u length (8 bytes).
  const std::size_t at = phi->offset + 40;
  for (int i = 0; i < 8; ++i) bytes[at + i] = (i == 7) ? '\x10' : '\0';
  // Re-CRC the section and the table so only the length check can catch it.
  const std::uint32_t crc = crc32(bytes.data() + phi->offset, phi->size);
  std::size_t entry = 24;
  for (const auto& s : secs) {
    if (s.tag == "PHI") break;
    entry += 32;
  }
  for (int i = 0; i < 4; ++i) bytes[entry + 24 + i] = static_cast<char>((crc >> (8 * i)) & 0xff);
  const std::uint32_t tcrc = crc32(bytes.data() + 24, secs.size() * 32);
  for (int i = 0; i < 4; ++i) bytes[20 + i] = static_cast<char>((tcrc >> (8 * i)) & 0xff);
  const std::string msg = message_of(bytes);
  CHECK(msg.find("exceeds") != std::string::npos);
  CHECK(msg.find("section PHI") != std::string::npos);
}

TEST_CASE("dmap rejects an empty or one-byte section that has valid checksums", "[dmap]") {
  // Found by fuzz_dmap (tests/fuzz/corpus/dmap/empty_steps_section.dmap): a section of size 0
  // with a matching CRC made the payload archive throw a cereal::Exception while it was being
  // constructed, outside the loader's handler, and the process was terminated.
  for (const std::uint64_t size : {0u, 1u}) {
    const std::string good = serialize_dmap(small_map());
    const std::vector<DmapSection> secs = dmap_sections(good, "t.dmap");
    for (std::size_t k = 0; k < secs.size(); ++k) {
      INFO("section " << secs[k].tag << " cut to " << size << " bytes");
      std::string bytes = good;
      const std::size_t entry = 24 + 32 * k;
      for (int i = 0; i < 8; ++i) bytes[entry + 16 + i] = static_cast<char>((size >> (8 * i)) & 0xff);
      const std::uint32_t crc = crc32(bytes.data() + secs[k].offset, size);
      for (int i = 0; i < 4; ++i) bytes[entry + 24 + i] = static_cast<char>((crc >> (8 * i)) & 0xff);
      const std::uint32_t tcrc = crc32(bytes.data() + 24, secs.size() * 32);
      for (int i = 0; i < 4; ++i) bytes[20 + i] = static_cast<char>((tcrc >> (8 * i)) & 0xff);
      REQUIRE_NOTHROW(dmap_sections(bytes, "t.dmap"));  // only the payload is wrong
      const std::string msg = message_of(bytes);
      CHECK(msg.find("t.dmap: byte ") == 0);
      CHECK(msg.find("section " + secs[k].tag + ":") != std::string::npos);
      CHECK(msg.find(size == 0 ? "empty payload" : "truncated payload") != std::string::npos);
    }
  }
  // The fuzzer's own file (a STEPS section of size 0) gets the same one line.
  const std::string found = read_file(std::string(DIFFEOMAP_TESTS_DIR) + "/fuzz/corpus/dmap/empty_steps_section.dmap");
  CHECK(message_of(found) == "t.dmap: byte 1072: section STEPS: empty payload");
}

TEST_CASE("dmap write is atomic and read back", "[dmap]") {
  const std::string path = diffeomap::test::output_dir().string() + "/test_dmap_small.dmap";
  write_dmap(path, small_map());
  const DmapFile r = read_dmap(path);
  CHECK(r.steps.size() == 1);
  CHECK_THROWS_AS(read_dmap(path + ".missing"), Error);
}

TEST_CASE("golden scenario1 v1 file stays loadable", "[dmap][golden]") {
  const std::string path = std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-v1.dmap";
  if (!std::filesystem::exists(path)) {
    WARN("golden file not present: " << path);
    return;
  }
  const DmapFile m = read_dmap(path);
  CHECK(m.version == 1);
  CHECK(m.region.size() == 4);
  CHECK(m.obstacles.size() == 1);
  CHECK(!m.steps.empty());
  CHECK(m.collapse_points.size() == 1);
  CHECK(m.phi.u.size() == m.phi.grid.nodes());
  CHECK(m.stats.area_free == Approx(89.0).margin(1e-6));
  CHECK(m.decompositions.empty());  // written before the optional METHODS section existed
  for (const auto& s : m.steps) CHECK(s.root_core_fraction == kLegacyRootCoreFraction);
  CHECK_FALSE(m.geo);                 // version 1: planar
}

TEST_CASE("golden bled v2 file (geographic) stays loadable with its frame", "[dmap][golden][geo]") {
  // samples/bled.geojson compiled at --grid 49 by the first version-2 compiler (issue 16).
  const DmapFile m = read_dmap(std::string(DIFFEOMAP_TESTS_DIR) + "/golden/bled-v2.dmap");
  CHECK(m.version == 2);
  CHECK(m.units == Units::m);
  REQUIRE(m.geo);
  CHECK(m.geo->origin().lon_deg == Approx(14.09325).margin(1e-12));
  CHECK(m.geo->origin().lat_deg == Approx(46.36225).margin(1e-12));
  CHECK(m.obstacles.size() == 5);
  CHECK(m.stats.area_free == Approx(3.28186e6).epsilon(1e-5));  // m², as validate reports
  CHECK(m.phi.u.size() == m.phi.grid.nodes());
  for (const auto& s : m.steps) {  // version 2: linear profiles, the old root core
    CHECK(s.concentration == 0.0);
    CHECK(s.root_core_fraction == kLegacyRootCoreFraction);
  }
}

TEST_CASE("golden scenario1 v3 file (root profile, composed score) stays loadable with its profiles",
          "[dmap][golden]") {
  // samples/scenario1.geojson compiled at --grid 49 --point-profile root --edge-score composed by
  // the first version-3 compiler (issue 20): two concentrated back collapses, one root collapse.
  const DmapFile m = read_dmap(std::string(DIFFEOMAP_TESTS_DIR) + "/golden/scenario1-root-composed-v3.dmap");
  CHECK(m.version == 3);
  REQUIRE(m.steps.size() == 3);
  for (const auto& s : m.steps) {
    if (s.kind == StepKind::edge_back) CHECK(s.concentration == 64.0);
    if (s.kind == StepKind::point_collapse_root) CHECK(s.root_core_fraction == kRootCoreFraction);
  }
  CHECK(m.steps[2].kind == StepKind::point_collapse_root);
  CHECK(m.collapse_points.size() == 1);
  CHECK(m.phi.u.size() == m.phi.grid.nodes());
  CHECK(m.stats.area_free == Approx(89.0).margin(1e-6));
}

TEST_CASE("dmap GEO section: a geographic map keeps its frame, planar maps have none", "[dmap][geo]") {
  DmapFile m = small_map();
  const std::string planar = serialize_dmap(m);
  for (const auto& s : dmap_sections(planar, "planar.dmap")) CHECK(s.tag != "GEO");
  CHECK_FALSE(parse_dmap(planar, "planar.dmap").geo);
  m.units = Units::m;
  m.geo = GeoFrame({14.09325, 46.36225});
  const std::string bytes = serialize_dmap(m);
  const DmapFile r = parse_dmap(bytes, "geo.dmap");
  CHECK(r.version == kDmapFormatVersion);
  REQUIRE(r.geo);
  CHECK(r.geo->origin().lon_deg == 14.09325);
  CHECK(r.geo->origin().lat_deg == 46.36225);
  CHECK((r.geo->to_local({14.1, 46.37}) - m.geo->to_local({14.1, 46.37})).norm() == 0.0);
  CHECK(serialize_dmap(r) == bytes);
  // A geographic map in km is inconsistent (its frame measures metres): refused on load.
  m.units = Units::km;
  CHECK_THAT(message_of(serialize_dmap(m)), Catch::Matchers::Contains("section GEO: a geographic map must be in metres"));
}

TEST_CASE("dmap METHODS section: a polygon index out of range is refused", "[dmap]") {
  DmapFile m = small_map();
  m.decompositions = {{false, 5, "paper"}};
  const std::string bytes = serialize_dmap(m);
  try {
    parse_dmap(bytes, "crafted.dmap");
    FAIL("accepted an obstacle index beyond the obstacles");
  } catch (const Error& e) {
    CHECK_THAT(e.what(), Catch::Matchers::Contains("section METHODS: obstacle index 5 out of range"));
    CHECK_THAT(e.what(), Catch::Matchers::StartsWith("crafted.dmap: byte "));
  }
  m.decompositions = {{true, 0, "paper"}};  // no bays
  CHECK_THROWS_AS(parse_dmap(serialize_dmap(m), "crafted.dmap"), Error);
}

TEST_CASE("dmap PROFILE section: a back step's concentration and a root core round-trip, bad ones are refused",
          "[dmap]") {
  DmapFile m = small_map();
  m.steps[0].kind = StepKind::point_collapse_root;
  m.steps[0].root_core_fraction = 0.02;
  MapStep back = m.steps[0];
  back.kind = StepKind::edge_back;
  back.centre = {5, -1};
  back.concentration = 16.0;
  m.steps.push_back(back);
  const std::string bytes = serialize_dmap(m);
  const DmapFile r = parse_dmap(bytes, "profile.dmap");
  REQUIRE(r.steps.size() == 2);
  CHECK(r.steps[0].concentration == 0.0);
  CHECK(r.steps[0].root_core_fraction == 0.02);
  CHECK(r.steps[1].concentration == 16.0);
  CHECK(serialize_dmap(r) == bytes);
  CHECK(MapStep{}.root_core_fraction == kRootCoreFraction);  // what a new map's steps carry

  const auto refused = [&](const DmapFile& bad, const std::string& what) {
    try {
      parse_dmap(serialize_dmap(bad), "crafted.dmap");
      FAIL("accepted " << what);
    } catch (const Error& e) {
      CHECK_THAT(e.what(), Catch::Matchers::StartsWith("crafted.dmap: byte "));
      CHECK_THAT(e.what(), Catch::Matchers::Contains("section PROFILE: " + what));
    }
  };
  DmapFile bad = m;
  bad.steps[1].concentration = -1.0;
  refused(bad, "step 1: concentration -1");
  bad.steps[1].concentration = std::numeric_limits<double>::quiet_NaN();
  refused(bad, "step 1: concentration nan");
  bad.steps[1].concentration = 2 * kMaxConcentration;
  refused(bad, "step 1: concentration 2048");
  // A version-2 file has no PROFILE: a section under that tag there is not read, every step is
  // linear with the old root core.
  std::string as_v2 = bytes;
  as_v2[8] = 2;  // the version field is outside every checksum
  const DmapFile v2 = parse_dmap(as_v2, "v2.dmap");
  REQUIRE(v2.steps.size() == 2);
  CHECK(v2.steps[1].concentration == 0.0);
  CHECK(v2.steps[0].root_core_fraction == kLegacyRootCoreFraction);

  // Crafted files: the rebuild itself loads; a version-3 file without PROFILE, or with the
  // profiles of a one-step map for two steps, is refused.
  CHECK(parse_dmap(rebuilt(bytes, {}), "same.dmap").steps.size() == 2);
  CHECK_THAT(message_of(rebuilt(bytes, {{"PROFILE", std::nullopt}})), Catch::Matchers::Contains("missing section PROFILE"));
  DmapFile one_step = m;
  one_step.steps.pop_back();
  const std::string short_profile = payload_of(serialize_dmap(one_step), "PROFILE");
  CHECK_THAT(message_of(rebuilt(bytes, {{"PROFILE", short_profile}})),
             Catch::Matchers::Contains("section PROFILE: 1 profiles for 2 steps"));

  bad = m;
  bad.steps[0].concentration = 4.0;  // a point collapse has no edge profile
  refused(bad, "step 0: a concentrated profile on a point-root step");
  bad = m;
  bad.steps[0].root_core_fraction = 0.0;
  refused(bad, "step 0: root core fraction 0 outside (0, 0.1]");
  bad.steps[0].root_core_fraction = 0.5;
  refused(bad, "step 0: root core fraction 0.5 outside (0, 0.1]");
}
