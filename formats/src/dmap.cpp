// The .dmap file: header, section table, CRC-32 per section, cereal portable-binary payloads.
// docs/dmap-format.md is the byte-level specification; keep the two in step.
#include "diffeomap/formats/dmap.hpp"

#include <boost/crc.hpp>
#include <cereal/archives/portable_binary.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <sstream>
#include <type_traits>
#include <unistd.h>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/io.hpp"

namespace diffeomap::formats {

const char* to_string(StepKind kind) {
  switch (kind) {
    case StepKind::point_collapse: return "point";
    case StepKind::edge_front: return "front";
    case StepKind::edge_back: return "back";
    case StepKind::edge_parallel: return "parallel";
    case StepKind::point_collapse_root: return "point-root";
  }
  return "?";
}

std::uint32_t crc32(const void* data, std::size_t size) {
  boost::crc_32_type crc;
  crc.process_bytes(data, size);
  return crc.checksum();
}

namespace {

constexpr std::uint32_t kEndianMarker = 0x01020304u;
constexpr std::size_t kHeaderSize = 24;      // magic, version, marker, count, table CRC
constexpr std::size_t kSectionEntrySize = 32; // tag[8], offset u64, size u64, crc u32, reserved u32
constexpr std::uint32_t kMaxSections = 64;

// ---- little-endian helpers for the fixed header ---------------------------------------------
void put_u32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}
void put_u64(std::string& s, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}
std::uint32_t get_u32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}
std::uint64_t get_u64(const std::string& s, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}

// ---- payload writer ---------------------------------------------------------------------------
class Writer {
 public:
  Writer() : ar_(os_) {}
  template <class T>
  void scalar(T v) { ar_(v); }
  void str(const std::string& s) {
    ar_(cereal::make_size_tag(static_cast<cereal::size_type>(s.size())));
    ar_(cereal::binary_data(s.data(), s.size()));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    static_assert(std::is_arithmetic<T>::value, "arithmetic vectors only");
    ar_(cereal::make_size_tag(static_cast<cereal::size_type>(v.size())));
    if (!v.empty()) ar_(cereal::binary_data(v.data(), v.size() * sizeof(T)));
  }
  void point(const Point2& p) { ar_(p.x(), p.y()); }
  void ring(const Ring& r) {
    std::vector<double> flat;
    flat.reserve(2 * r.size());
    for (const auto& p : r) {
      flat.push_back(p.x());
      flat.push_back(p.y());
    }
    vec(flat);
  }
  void rings(const std::vector<Ring>& rs) {
    ar_(cereal::make_size_tag(static_cast<cereal::size_type>(rs.size())));
    for (const auto& r : rs) ring(r);
  }
  void grid(const GridSpec& g) {
    point(g.origin);
    point(g.spacing);
    ar_(static_cast<std::int32_t>(g.size.x()), static_cast<std::int32_t>(g.size.y()));
  }
  std::string bytes() { return os_.str(); }

 private:
  std::ostringstream os_;
  cereal::PortableBinaryOutputArchive ar_;
};

// ---- payload reader: every length is checked against the bytes left in the section -----------
class Reader {
 public:
  Reader(const std::string& payload, std::size_t file_offset, const std::string& path,
         const std::string& tag)
      : is_(payload), ar_(is_), size_(payload.size()), base_(file_offset), path_(path), tag_(tag) {}

  [[noreturn]] void fail(const std::string& what) {
    throw Error(path_ + ": byte " + std::to_string(base_ + pos()) + ": section " + tag_ + ": " + what);
  }
  std::size_t pos() {
    const auto p = is_.tellg();
    return p < 0 ? size_ : static_cast<std::size_t>(p);
  }
  std::size_t left() { return size_ - std::min(size_, pos()); }

  template <class T>
  T scalar() {
    if (left() < sizeof(T)) fail("truncated payload");
    T v{};
    ar_(v);
    return v;
  }
  std::uint64_t length(std::size_t element_size) {
    cereal::size_type n = 0;
    if (left() < sizeof(std::uint64_t)) fail("truncated payload");
    ar_(cereal::make_size_tag(n));
    if (element_size > 0 && n > left() / element_size)
      fail("length " + std::to_string(n) + " exceeds the " + std::to_string(left()) +
           " bytes left in the section");
    return n;
  }
  std::string str() {
    const std::uint64_t n = length(1);
    std::string s(n, '\0');
    if (n) ar_(cereal::binary_data(s.data(), n));
    return s;
  }
  template <class T>
  std::vector<T> vec() {
    const std::uint64_t n = length(sizeof(T));
    std::vector<T> v(n);
    if (n) ar_(cereal::binary_data(v.data(), n * sizeof(T)));
    return v;
  }
  Point2 point() {
    const double x = scalar<double>();
    const double y = scalar<double>();
    return Point2(x, y);
  }
  Ring ring() {
    const std::size_t at = pos();
    const std::vector<double> flat = vec<double>();
    if (flat.size() % 2 != 0) {
      throw Error(path_ + ": byte " + std::to_string(base_ + at) + ": section " + tag_ +
                  ": ring with an odd number of coordinates");
    }
    Ring r(flat.size() / 2);
    for (std::size_t i = 0; i < r.size(); ++i) r[i] = Point2(flat[2 * i], flat[2 * i + 1]);
    return r;
  }
  std::vector<Ring> rings() {
    const std::uint64_t n = length(8);
    std::vector<Ring> rs;
    rs.reserve(n);
    for (std::uint64_t i = 0; i < n; ++i) rs.push_back(ring());
    return rs;
  }
  GridSpec grid() {
    GridSpec g;
    g.origin = point();
    g.spacing = point();
    const auto nx = scalar<std::int32_t>();
    const auto ny = scalar<std::int32_t>();
    if (nx < 0 || ny < 0) fail("negative grid size");
    g.size = Size2(nx, ny);
    return g;
  }
  void finish() {
    if (left() != 0) fail(std::to_string(left()) + " unexpected trailing bytes");
  }

 private:
  std::istringstream is_;
  cereal::PortableBinaryInputArchive ar_;
  std::size_t size_, base_;
  const std::string& path_;
  std::string tag_;
};

// ---- sections ---------------------------------------------------------------------------------
std::string encode_meta(const DmapFile& m) {
  Writer w;
  w.scalar<std::uint8_t>(m.units == Units::m ? 1 : 0);
  w.str(m.source);
  w.str(m.generator);
  w.scalar(m.stats.diameter);
  w.scalar(m.stats.area_region);
  w.scalar(m.stats.area_free);
  w.scalar(m.stats.area_hull);
  w.scalar(m.stats.compile_seconds);
  w.scalar(m.stats.grid_n);
  return w.bytes();
}
void decode_meta(Reader& r, DmapFile& m) {
  const auto u = r.scalar<std::uint8_t>();
  if (u > 1) r.fail("unknown unit code " + std::to_string(u));
  m.units = u == 1 ? Units::m : Units::km;
  m.source = r.str();
  m.generator = r.str();
  m.stats.diameter = r.scalar<double>();
  m.stats.area_region = r.scalar<double>();
  m.stats.area_free = r.scalar<double>();
  m.stats.area_hull = r.scalar<double>();
  m.stats.compile_seconds = r.scalar<double>();
  m.stats.grid_n = r.scalar<std::int32_t>();
}

std::string encode_source(const DmapFile& m) {
  Writer w;
  w.str(m.source_hash);
  return w.bytes();
}
void decode_source(Reader& r, DmapFile& m) { m.source_hash = r.str(); }

std::string encode_geom(const DmapFile& m) {
  Writer w;
  w.ring(m.region);
  w.ring(m.hull);
  w.rings(m.obstacles);
  w.rings(m.bays);
  w.ring(m.collapse_points);
  return w.bytes();
}
void decode_geom(Reader& r, DmapFile& m) {
  m.region = r.ring();
  m.hull = r.ring();
  m.obstacles = r.rings();
  m.bays = r.rings();
  m.collapse_points = r.ring();
  if (m.region.size() < 3) r.fail("region ring with fewer than 3 vertices");
  if (m.hull.size() < 3) r.fail("hull ring with fewer than 3 vertices");
}

std::string encode_cells(const DmapFile& m) {
  Writer w;
  w.scalar<std::uint64_t>(m.cells.size());
  for (const auto& c : m.cells) {
    w.ring(c.ring);
    w.scalar<std::int32_t>(c.situation);
    w.scalar<std::int32_t>(c.common_edges);
    w.scalar<std::uint8_t>(c.bay ? 1 : 0);
    w.scalar<std::int32_t>(c.polygon);
    w.scalar<std::int32_t>(c.piece);
  }
  return w.bytes();
}
void decode_cells(Reader& r, DmapFile& m) {
  const auto n = r.scalar<std::uint64_t>();
  if (n > r.left() / 8) r.fail("cell count " + std::to_string(n) + " exceeds the section");
  m.cells.resize(n);
  for (auto& c : m.cells) {
    c.ring = r.ring();
    c.situation = r.scalar<std::int32_t>();
    c.common_edges = r.scalar<std::int32_t>();
    c.bay = r.scalar<std::uint8_t>() != 0;
    c.polygon = r.scalar<std::int32_t>();
    c.piece = r.scalar<std::int32_t>();
  }
}

std::string encode_steps(const DmapFile& m) {
  Writer w;
  w.scalar<std::uint64_t>(m.steps.size());
  for (const auto& s : m.steps) {
    w.scalar<std::uint8_t>(static_cast<std::uint8_t>(s.kind));
    w.point(s.centre);
    w.point(s.direction);
    w.ring(s.cell);
    w.ring(s.piece);
    w.scalar<std::int32_t>(s.obstacle);
    w.scalar<std::int32_t>(s.bay);
    w.scalar<std::int32_t>(s.piece_index);
    w.scalar<std::int32_t>(s.situation);
  }
  return w.bytes();
}
void decode_steps(Reader& r, DmapFile& m) {
  const auto n = r.scalar<std::uint64_t>();
  if (n > r.left() / 8) r.fail("step count " + std::to_string(n) + " exceeds the section");
  m.steps.resize(n);
  for (std::size_t i = 0; i < m.steps.size(); ++i) {
    auto& s = m.steps[i];
    const auto k = r.scalar<std::uint8_t>();
    if (k > static_cast<std::uint8_t>(StepKind::point_collapse_root)) r.fail("step " + std::to_string(i) + ": unknown kind " + std::to_string(k));
    s.kind = static_cast<StepKind>(k);
    s.centre = r.point();
    s.direction = r.point();
    s.cell = r.ring();
    s.piece = r.ring();
    s.obstacle = r.scalar<std::int32_t>();
    s.bay = r.scalar<std::int32_t>();
    s.piece_index = r.scalar<std::int32_t>();
    s.situation = r.scalar<std::int32_t>();
    s.root_core_fraction = m.version < 3 ? kLegacyRootCoreFraction : kRootCoreFraction;  // PROFILE overrides
    if (s.cell.size() < 3 || s.piece.size() < 3)
      r.fail("step " + std::to_string(i) + ": cell or piece with fewer than 3 vertices");
    for (const auto* ring : {&s.cell, &s.piece})
      for (const auto& p : *ring)
        if (!std::isfinite(p.x()) || !std::isfinite(p.y()))
          r.fail("step " + std::to_string(i) + ": non-finite coordinate");
    if (s.kind == StepKind::edge_parallel && !(s.direction.norm() > 0.0))
      r.fail("step " + std::to_string(i) + ": parallel step without a direction");
  }
}

// PROFILE (version 3): the parameters of each step's profile, in step order.
std::string encode_profile(const DmapFile& m) {
  Writer w;
  w.scalar<std::uint64_t>(m.steps.size());
  for (const auto& s : m.steps) {
    w.scalar(s.concentration);
    w.scalar(s.root_core_fraction);
  }
  return w.bytes();
}
void decode_profile(Reader& r, DmapFile& m) {
  const auto n = r.scalar<std::uint64_t>();
  if (n != m.steps.size())
    r.fail(std::to_string(n) + " profiles for " + std::to_string(m.steps.size()) + " steps");
  for (std::size_t i = 0; i < m.steps.size(); ++i) {
    auto& s = m.steps[i];
    s.concentration = r.scalar<double>();
    if (!(s.concentration >= 0.0 && s.concentration <= kMaxConcentration)) {
      std::ostringstream msg;
      msg << "step " << i << ": concentration " << s.concentration << " outside [0, " << kMaxConcentration << "]";
      r.fail(msg.str());
    }
    if (s.concentration > 0.0 && s.kind != StepKind::edge_back)
      r.fail("step " + std::to_string(i) + ": a concentrated profile on a " + to_string(s.kind) + " step");
    s.root_core_fraction = r.scalar<double>();
    if (!(s.root_core_fraction > 0.0 && s.root_core_fraction <= kMaxRootCoreFraction)) {
      std::ostringstream msg;
      msg << "step " << i << ": root core fraction " << s.root_core_fraction << " outside (0, " << kMaxRootCoreFraction
          << "]";
      r.fail(msg.str());
    }
  }
}

void check_grid(Reader& r, const GridSpec& g, const char* what) {
  if (g.nodes() > 0 && !(g.spacing.x() > 0.0 && g.spacing.y() > 0.0))
    r.fail(std::string(what) + ": non-positive grid spacing");
}
template <class T>
void check_count(Reader& r, const std::vector<T>& v, std::size_t expected, const char* what) {
  if (v.size() != expected)
    r.fail(std::string(what) + ": " + std::to_string(v.size()) + " values for " +
           std::to_string(expected) + " grid nodes");
}

// ---- tables: coordinates as f64, or (float32) as f32 displacements from their grid node --------
/// value − node per channel, as float (axis 0: x, 1: y of the node).
std::vector<float> displacement(const GridSpec& g, const std::vector<double>& v, int axis) {
  std::vector<float> out(v.size());
  for (int j = 0, k = 0; j < g.size.y(); ++j)
    for (int i = 0; i < g.size.x(); ++i, ++k)
      out[static_cast<std::size_t>(k)] = static_cast<float>(v[static_cast<std::size_t>(k)] - g.node(i, j)[axis]);
  return out;
}
std::vector<double> from_displacement(const GridSpec& g, const std::vector<float>& d, int axis) {
  std::vector<double> out(d.size());
  for (int j = 0, k = 0; j < g.size.y(); ++j)
    for (int i = 0; i < g.size.x(); ++i, ++k)
      out[static_cast<std::size_t>(k)] = g.node(i, j)[axis] + static_cast<double>(d[static_cast<std::size_t>(k)]);
  return out;
}
std::vector<float> to_float(const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); }
std::vector<double> to_double(const std::vector<float>& v) { return std::vector<double>(v.begin(), v.end()); }

/// The two coordinate channels of a table, as the precision stores them.
void write_coordinates(Writer& w, const GridSpec& g, const std::vector<double>& x, const std::vector<double>& y,
                       TablePrecision p) {
  if (p == TablePrecision::float64) {
    w.vec(x);
    w.vec(y);
  } else {
    w.vec(displacement(g, x, 0));
    w.vec(displacement(g, y, 1));
  }
}
void read_coordinates(Reader& r, const GridSpec& g, std::vector<double>& x, std::vector<double>& y, TablePrecision p,
                      const char* table) {
  if (p == TablePrecision::float64) {
    x = r.vec<double>();
    y = r.vec<double>();
  } else {
    const std::vector<float> dx = r.vec<float>(), dy = r.vec<float>();
    check_count(r, dx, g.nodes(), (std::string(table) + " x").c_str());
    check_count(r, dy, g.nodes(), (std::string(table) + " y").c_str());
    x = from_displacement(g, dx, 0);
    y = from_displacement(g, dy, 1);
  }
}

std::string encode_phi(const PhiTable& t, TablePrecision p) {
  Writer w;
  w.grid(t.grid);
  write_coordinates(w, t.grid, t.u, t.v, p);
  w.vec(t.jacobian);
  w.vec(t.flags);
  return w.bytes();
}
void decode_phi(Reader& r, PhiTable& t, TablePrecision p) {
  t.grid = r.grid();
  check_grid(r, t.grid, "phi grid");
  read_coordinates(r, t.grid, t.u, t.v, p, "phi");
  t.jacobian = r.vec<float>();
  t.flags = r.vec<std::uint8_t>();
  const std::size_t n = t.grid.nodes();
  check_count(r, t.u, n, "phi u");
  check_count(r, t.v, n, "phi v");
  check_count(r, t.jacobian, 4 * n, "phi jacobian (4 per node)");
  check_count(r, t.flags, n, "phi flags");
}

std::string encode_phi_inv(const PhiInvTable& t, TablePrecision p) {
  Writer w;
  w.grid(t.grid);
  write_coordinates(w, t.grid, t.x, t.y, p);
  w.vec(t.det);
  w.vec(t.flags);
  return w.bytes();
}
void decode_phi_inv(Reader& r, PhiInvTable& t, TablePrecision p) {
  t.grid = r.grid();
  check_grid(r, t.grid, "phi-inv grid");
  read_coordinates(r, t.grid, t.x, t.y, p, "phi-inv");
  t.det = r.vec<float>();
  t.flags = r.vec<std::uint8_t>();
  const std::size_t n = t.grid.nodes();
  check_count(r, t.x, n, "phi-inv x");
  check_count(r, t.y, n, "phi-inv y");
  check_count(r, t.det, n, "phi-inv det");
  check_count(r, t.flags, n, "phi-inv flags");
}

std::string encode_resample(const ResampleTable& t, TablePrecision p) {
  Writer w;
  w.grid(t.grid);
  write_coordinates(w, t.grid, t.x, t.y, p);
  if (p == TablePrecision::float64) {
    w.vec(t.weight);
  } else {
    w.vec(to_float(t.weight));
  }
  return w.bytes();
}
void decode_resample(Reader& r, ResampleTable& t, TablePrecision p) {
  t.grid = r.grid();
  check_grid(r, t.grid, "resample grid");
  read_coordinates(r, t.grid, t.x, t.y, p, "resample");
  t.weight = p == TablePrecision::float64 ? r.vec<double>() : to_double(r.vec<float>());
  const std::size_t n = t.grid.nodes();
  check_count(r, t.x, n, "resample x");
  check_count(r, t.y, n, "resample y");
  check_count(r, t.weight, n, "resample weight");
}

std::string encode_methods(const DmapFile& m) {
  Writer w;
  w.scalar<std::uint64_t>(m.decompositions.size());
  for (const auto& d : m.decompositions) {
    w.scalar<std::uint8_t>(d.bay ? 1 : 0);
    w.scalar<std::int32_t>(d.polygon);
    w.str(d.method);
  }
  return w.bytes();
}
void decode_methods(Reader& r, DmapFile& m) {
  const auto n = r.scalar<std::uint64_t>();
  if (n > r.left() / 13) r.fail("decomposition count " + std::to_string(n) + " exceeds the section");
  m.decompositions.resize(static_cast<std::size_t>(n));
  for (auto& d : m.decompositions) {
    const auto bay = r.scalar<std::uint8_t>();
    if (bay > 1) r.fail("bay flag " + std::to_string(bay) + " is not 0 or 1");
    d.bay = bay == 1;
    d.polygon = r.scalar<std::int32_t>();
    const std::size_t count = d.bay ? m.bays.size() : m.obstacles.size();
    if (d.polygon < 0 || static_cast<std::size_t>(d.polygon) >= count)
      r.fail(std::string(d.bay ? "bay" : "obstacle") + " index " + std::to_string(d.polygon) + " out of range");
    d.method = r.str();
  }
}

// GEO (version 2): the local frame of a geographic map.
std::string encode_geo(const DmapFile& m) {
  Writer w;
  w.scalar<std::uint8_t>(static_cast<std::uint8_t>(m.geo->projection()));
  w.scalar(m.geo->origin().lon_deg);
  w.scalar(m.geo->origin().lat_deg);
  return w.bytes();
}
void decode_geo(Reader& r, DmapFile& m) {
  const auto projection = r.scalar<std::uint8_t>();
  if (projection != static_cast<std::uint8_t>(Projection::transverse_mercator))
    r.fail("unknown projection code " + std::to_string(projection));
  const double lon = r.scalar<double>();
  const double lat = r.scalar<double>();
  if (!(std::abs(lon) <= 180.0) || !(std::abs(lat) <= 90.0 - kPoleMarginDeg))
    r.fail("projection origin out of range");
  if (m.units != Units::m) r.fail("a geographic map must be in metres (META says km)");
  m.geo = GeoFrame({lon, lat});
}

struct SectionCodec {
  const char* tag;
  std::function<std::string(const DmapFile&)> encode;
  std::function<void(Reader&, DmapFile&)> decode;
  bool optional = false;  ///< a file may lack it (METHODS: older writers; GEO: planar maps)
  /// A table section: written only for maps of this precision; a file has the section of its
  /// precision, and the other one's absence is no defect.
  std::optional<TablePrecision> precision;
  /// The first format version that has the section: older files are read without it (their
  /// defaults), whatever they hold under its tag.
  std::uint32_t since_version = 1;
};

bool table_codec(const SectionCodec& c, TablePrecision p) { return !c.precision || *c.precision == p; }

const std::vector<SectionCodec>& codecs() {
  static const std::vector<SectionCodec> c = {
      {"META", encode_meta, decode_meta, false, std::nullopt},
      {"GEOM", encode_geom, decode_geom, false, std::nullopt},
      {"CELLS", encode_cells, decode_cells, false, std::nullopt},
      {"STEPS", encode_steps, decode_steps, false, std::nullopt},
      {"PHI", [](const DmapFile& m) { return encode_phi(m.phi, TablePrecision::float64); },
       [](Reader& r, DmapFile& m) { decode_phi(r, m.phi, TablePrecision::float64); }, false, TablePrecision::float64},
      {"PHIINV", [](const DmapFile& m) { return encode_phi_inv(m.phi_inv, TablePrecision::float64); },
       [](Reader& r, DmapFile& m) { decode_phi_inv(r, m.phi_inv, TablePrecision::float64); }, false,
       TablePrecision::float64},
      {"RESAMPLE", [](const DmapFile& m) { return encode_resample(m.resample, TablePrecision::float64); },
       [](Reader& r, DmapFile& m) { decode_resample(r, m.resample, TablePrecision::float64); }, false,
       TablePrecision::float64},
      {"PHI32", [](const DmapFile& m) { return encode_phi(m.phi, TablePrecision::float32); },
       [](Reader& r, DmapFile& m) { decode_phi(r, m.phi, TablePrecision::float32); }, false, TablePrecision::float32},
      {"PHIINV32", [](const DmapFile& m) { return encode_phi_inv(m.phi_inv, TablePrecision::float32); },
       [](Reader& r, DmapFile& m) { decode_phi_inv(r, m.phi_inv, TablePrecision::float32); }, false,
       TablePrecision::float32},
      {"RESAMP32", [](const DmapFile& m) { return encode_resample(m.resample, TablePrecision::float32); },
       [](Reader& r, DmapFile& m) { decode_resample(r, m.resample, TablePrecision::float32); }, false,
       TablePrecision::float32},
      {"METHODS", encode_methods, decode_methods, true, std::nullopt},
      {"GEO", encode_geo, decode_geo, true, std::nullopt, 2},
      {"PROFILE", encode_profile, decode_profile, false, std::nullopt, 3},
      // optional: maps compiled from memory have no source file; older readers skip the tag
      {"SOURCE", encode_source, decode_source, true, std::nullopt, 3},
  };
  return c;
}

[[noreturn]] void fail_at(const std::string& path, std::size_t offset, const std::string& what) {
  throw Error(path + ": byte " + std::to_string(offset) + ": " + what);
}

}  // namespace

const char* to_string(TablePrecision precision) {
  return precision == TablePrecision::float32 ? "float" : "double";
}

void round_tables_to_precision(DmapFile& map) {
  if (map.precision != TablePrecision::float32) return;
  const auto round = [](const GridSpec& g, std::vector<double>& v, int axis) {
    v = from_displacement(g, displacement(g, v, axis), axis);
  };
  round(map.phi.grid, map.phi.u, 0);
  round(map.phi.grid, map.phi.v, 1);
  round(map.phi_inv.grid, map.phi_inv.x, 0);
  round(map.phi_inv.grid, map.phi_inv.y, 1);
  round(map.resample.grid, map.resample.x, 0);
  round(map.resample.grid, map.resample.y, 1);
  map.resample.weight = to_double(to_float(map.resample.weight));
}

std::string serialize_dmap(const DmapFile& map) {
  std::vector<std::pair<std::string, std::string>> payloads;
  for (const auto& c : codecs())
    if (table_codec(c, map.precision) && (map.geo || std::string(c.tag) != "GEO") &&
        (!map.source_hash.empty() || std::string(c.tag) != "SOURCE"))
      payloads.emplace_back(c.tag, c.encode(map));
  const std::size_t n = payloads.size();
  std::string out;
  out.append(kDmapMagic.data(), kDmapMagic.size());
  put_u32(out, kDmapFormatVersion);
  put_u32(out, kEndianMarker);
  put_u32(out, static_cast<std::uint32_t>(n));
  put_u32(out, 0);  // table CRC, patched below
  std::uint64_t offset = kHeaderSize + n * kSectionEntrySize;
  std::string table;
  for (const auto& [tag, bytes] : payloads) {
    offset = (offset + 7) & ~std::uint64_t{7};
    char name[8] = {0};
    std::memcpy(name, tag.data(), std::min<std::size_t>(8, tag.size()));
    table.append(name, 8);
    put_u64(table, offset);
    put_u64(table, bytes.size());
    put_u32(table, crc32(bytes.data(), bytes.size()));
    put_u32(table, 0);
    offset += bytes.size();
  }
  const std::uint32_t table_crc = crc32(table.data(), table.size());
  for (int i = 0; i < 4; ++i) out[20 + i] = static_cast<char>((table_crc >> (8 * i)) & 0xffu);
  out += table;
  for (const auto& [tag, bytes] : payloads) {
    while (out.size() % 8 != 0) out.push_back('\0');
    out += bytes;
  }
  return out;
}

std::vector<DmapSection> dmap_sections(const std::string& bytes, const std::string& path) {
  if (bytes.size() < kHeaderSize) fail_at(path, bytes.size(), "truncated header (not a .dmap file?)");
  if (std::memcmp(bytes.data(), kDmapMagic.data(), kDmapMagic.size()) != 0)
    fail_at(path, 0, "bad magic: not a .dmap file");
  const std::uint32_t version = get_u32(bytes, 8);
  if (version < kDmapOldestReadVersion || version > kDmapFormatVersion) {
    fail_at(path, 8, "format version " + std::to_string(version) + " is not supported: this build reads versions " +
                         std::to_string(kDmapOldestReadVersion) + " to " + std::to_string(kDmapFormatVersion) +
                         " (recompile the map with this mapcompiler)");
  }
  const std::uint32_t marker = get_u32(bytes, 12);
  if (marker != kEndianMarker) {
    std::ostringstream m;
    m << "bad endianness marker 0x" << std::hex << marker << " (expected 0x1020304 little-endian)";
    fail_at(path, 12, m.str());
  }
  const std::uint32_t n = get_u32(bytes, 16);
  if (n == 0 || n > kMaxSections) fail_at(path, 16, "implausible section count " + std::to_string(n));
  const std::size_t table_end = kHeaderSize + static_cast<std::size_t>(n) * kSectionEntrySize;
  if (bytes.size() < table_end) fail_at(path, bytes.size(), "truncated section table");
  const std::uint32_t table_crc = get_u32(bytes, 20);
  if (crc32(bytes.data() + kHeaderSize, table_end - kHeaderSize) != table_crc)
    fail_at(path, kHeaderSize, "section table CRC mismatch (file damaged)");
  std::vector<DmapSection> out;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::size_t e = kHeaderSize + i * kSectionEntrySize;
    DmapSection s;
    const char* name = bytes.data() + e;
    s.tag.assign(name, strnlen(name, 8));
    s.offset = get_u64(bytes, e + 8);
    s.size = get_u64(bytes, e + 16);
    s.crc32 = get_u32(bytes, e + 24);
    if (s.offset < table_end || s.offset > bytes.size() || s.size > bytes.size() - s.offset) {
      fail_at(path, std::min<std::uint64_t>(s.offset, bytes.size()),
              "section " + s.tag + " (offset " + std::to_string(s.offset) + ", " +
                  std::to_string(s.size) + " bytes) lies beyond the end of the file (" +
                  std::to_string(bytes.size()) + " bytes): truncated?");
    }
    if (crc32(bytes.data() + s.offset, s.size) != s.crc32)
      fail_at(path, s.offset, "section " + s.tag + ": CRC-32 mismatch (file damaged)");
    out.push_back(s);
  }
  return out;
}

namespace {
/// Decodes the sections of a validated file that `wanted` selects (by tag) into a DmapFile.
template <class Wanted>
DmapFile decode_sections(const std::string& bytes, const std::string& path, const Wanted& wanted) {
  const std::vector<DmapSection> sections = dmap_sections(bytes, path);
  std::map<std::string, const DmapSection*> by_tag;
  for (const auto& s : sections) by_tag[s.tag] = &s;
  DmapFile m;
  m.version = get_u32(bytes, 8);
  // The tables' precision is the one whose sections the file has (float64 when it has neither:
  // the missing PHI is then reported).
  m.precision = by_tag.count("PHI32") && !by_tag.count("PHI") ? TablePrecision::float32 : TablePrecision::float64;
  for (const auto& c : codecs()) {
    if (!table_codec(c, m.precision) || !wanted(std::string(c.tag))) continue;
    // A section of a later version is not ours to interpret in an older file (version 1 has no
    // GEO: planar; versions 1-2 have no PROFILE: linear steps, the legacy root core).
    if (m.version < c.since_version) continue;
    auto it = by_tag.find(c.tag);
    if (it == by_tag.end()) {
      if (c.optional) continue;
      fail_at(path, kHeaderSize, std::string("missing section ") + c.tag);
    }
    const DmapSection& s = *it->second;
    const std::string payload = bytes.substr(s.offset, s.size);
    // Every payload starts with the portable archive's endianness byte, which the archive reads
    // when it is constructed (outside the try below): an empty section has none.
    if (payload.empty()) fail_at(path, s.offset, "section " + s.tag + ": empty payload");
    Reader r(payload, s.offset, path, s.tag);
    try {
      c.decode(r, m);
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      r.fail(std::string("malformed payload: ") + e.what());
    }
    r.finish();
  }
  return m;
}
}  // namespace

DmapFile parse_dmap(const std::string& bytes, const std::string& path) {
  return decode_sections(bytes, path, [](const std::string&) { return true; });
}

DmapFile read_dmap(const std::string& path) { return parse_dmap(read_file(path), path); }

DmapProvenance read_dmap_provenance(const std::string& path) {
  const DmapFile m =
      decode_sections(read_file(path), path, [](const std::string& tag) { return tag == "META" || tag == "SOURCE"; });
  return {m.source, m.source_hash, m.generator};
}

void write_dmap(const std::string& path, const DmapFile& map) {
  write_file_atomically(path, serialize_dmap(map));
}

}  // namespace diffeomap::formats
