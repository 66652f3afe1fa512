// Checkpoints of the whole search state with Boost.Serialization (binary archive inside a small
// checksummed envelope, so that a damaged file is rejected before the archive is parsed).

#include <boost/archive/binary_iarchive.hpp>
#include <boost/archive/binary_oarchive.hpp>
#include <boost/serialization/string.hpp>
#include <boost/serialization/vector.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/runtime/swarm.hpp"

namespace diffeomap::runtime {

namespace {
constexpr char kMagic[8] = {'D', 'M', 'C', 'K', 'P', 'T', '0', '1'};
constexpr std::uint32_t kVersion = 2;  // 2: quadrature

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

template <class Ar>
void point(Ar& ar, Point2& p) {
  double x = p.x(), y = p.y();
  ar& x& y;
  p = Point2(x, y);
}
/// An enumeration as an int; on load a value past `last` (a crafted or damaged archive whose
/// checksum still matches) is refused rather than cast into an enumerator that does not exist.
template <class Ar, class E>
void enumv(Ar& ar, E& e, E last) {
  int v = static_cast<int>(e);
  ar& v;
  if (v < 0 || v > static_cast<int>(last))
    throw Error("checkpoint: enumeration value " + std::to_string(v) + " out of range");
  e = static_cast<E>(v);
}
template <class Ar>
void params(Ar& ar, SwarmParams& p) {
  SensorParams& s = p.sensor;
  ar& s.height_km& s.alpha_deg& s.beta_deg& s.gamma_deg& s.p0& s.false_alarm& s.lambda& s.p_max;
  enumv(ar, s.orientation, FovOrientation::axis);
  enumv(ar, p.map.rule, UpdateRule::fov);
  ar& p.map.confirm_looks& p.map.found_clear_radius_km& p.map.candidate_tp;
  ControlParams& c = p.control;
  ar& c.gain& c.dt_s& c.v_max_km_s& c.max_turn_deg& c.clearance_km& c.reaim_directions;
  ar& p.cell_km& p.density_side& p.comm_range_km;
  enumv(ar, p.fusion, FusionRule::observations);
  enumv(ar, p.prior, PriorKind::mass);
  std::size_t n = p.target_means.size();
  ar& n;
  p.target_means.resize(n);
  for (Point2& m : p.target_means) point(ar, m);
  ar& p.sigma_km;
  enumv(ar, p.stage_switch, StageSwitch::information);
  ar& p.stop_tolerance_km& p.stop_steps& p.stagnation_change& p.stagnation_steps;
  enumv(ar, p.goal, GoalMode::footprint);
  ar& p.look_speed_fraction;
  enumv(ar, p.pick, GoalPick::greedy);
  ar& p.commit_ratio;
  enumv(ar, p.route, RouteMode::roadmap);
  enumv(ar, p.quadrature, Quadrature::pullback);
  ar& p.route_margin_km& p.route_release_km;
  ar& p.seed;
}
template <class Ar>
void uav(Ar& ar, UavState& u) {
  point(ar, u.position);
  ar& u.heading_rad;
  Point2 v = u.velocity;
  point(ar, v);
  u.velocity = v;
  enumv(ar, u.stage, Stage::T2);
  ar& u.still_steps;
  point(ar, u.goal);
  ar& u.detour& u.goal_node;
  point(ar, u.approach);
  ar& u.cell_mass& u.recent_change;
}
}  // namespace

/// Private access for the checkpoint code (declared friend in swarm.hpp / probability_map.hpp).
struct CheckpointAccess {
  template <class Ar>
  static void map_state(Ar& ar, ProbabilityMap& m) {
    enumv(ar, m.stage_, Stage::T2);
    ar& m.tp_& m.flags_& m.confirm_& m.touched_;
  }
  static void save(const Swarm& s, std::ostream& out);
  static Swarm restore(std::shared_ptr<const Transform> map, std::istream& in);
};

void CheckpointAccess::save(const Swarm& s, std::ostream& out) {
  std::ostringstream payload;
  {
    boost::archive::binary_oarchive ar(payload, boost::archive::no_header);
    std::string fp = s.map_->fingerprint();
    ar& fp;
    SwarmParams p = s.params_;
    params(ar, p);
    int step = s.step_;
    ar& step;
    std::ostringstream rng;
    rng << s.rng_;
    std::string rs = rng.str();
    ar& rs;
    std::size_t n = s.uavs_.size();
    ar& n;
    for (UavState u : s.uavs_) uav(ar, u);
    for (const ProbabilityMap& m : s.maps_) map_state(ar, const_cast<ProbabilityMap&>(m));
    std::vector<std::vector<std::int32_t>> found = s.found_;
    ar& found;
    std::size_t nd = s.declarations_.size();
    ar& nd;
    for (Declaration d : s.declarations_) {
      ar& d.step& d.uav& d.cell;
      point(ar, d.position);
    }
  }
  const std::string bytes = payload.str();
  const std::uint64_t size = bytes.size(), sum = fnv1a(bytes);
  out.write(kMagic, sizeof kMagic);
  out.write(reinterpret_cast<const char*>(&kVersion), sizeof kVersion);
  out.write(reinterpret_cast<const char*>(&size), sizeof size);
  out.write(reinterpret_cast<const char*>(&sum), sizeof sum);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

Swarm CheckpointAccess::restore(std::shared_ptr<const Transform> map, std::istream& in) {
  char magic[8] = {};
  std::uint32_t version = 0;
  std::uint64_t size = 0, sum = 0;
  in.read(magic, sizeof magic);
  if (!in || !std::equal(magic, magic + 8, kMagic))
    throw Error("checkpoint: byte 0: not a diffeomap checkpoint (bad magic)");
  in.read(reinterpret_cast<char*>(&version), sizeof version);
  if (!in || version != kVersion)
    throw Error("checkpoint: byte 8: unsupported version " + std::to_string(version) +
                " (this library reads " + std::to_string(kVersion) + ")");
  in.read(reinterpret_cast<char*>(&size), sizeof size);
  in.read(reinterpret_cast<char*>(&sum), sizeof sum);
  if (!in) throw Error("checkpoint: byte 12: truncated header");
  // Never allocate more than the stream holds.
  const auto here = in.tellg();
  in.seekg(0, std::ios::end);
  const auto end = in.tellg();
  in.seekg(here);
  if (here < 0 || end < here || static_cast<std::uint64_t>(end - here) < size)
    throw Error("checkpoint: byte 28: truncated payload (header says " + std::to_string(size) + " bytes)");
  std::string bytes(size, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (!in || fnv1a(bytes) != sum) throw Error("checkpoint: byte 28: checksum mismatch (damaged file)");
  try {
    std::istringstream payload(bytes);
    boost::archive::binary_iarchive ar(payload, boost::archive::no_header);
    std::string fp;
    ar& fp;
    if (fp != map->fingerprint())
      throw Error("checkpoint: saved on map '" + fp + "', not on '" + map->fingerprint() + "'");
    SwarmParams p;
    params(ar, p);
    int step = 0;
    ar& step;
    std::string rs;
    ar& rs;
    std::size_t n = 0;
    ar& n;
    if (n == 0 || n > 1000000) throw Error("checkpoint: implausible UAV count " + std::to_string(n));
    std::vector<UavState> uavs(n);
    for (UavState& u : uavs) uav(ar, u);
    // Construct with T1 stages, then overwrite every piece of state.
    std::vector<UavState> init = uavs;
    for (UavState& u : init) u.stage = Stage::T1;
    Swarm s(map, p, init);
    s.uavs_ = uavs;
    s.step_ = step;
    std::istringstream rng(rs);
    rng >> s.rng_;
    const std::size_t cells = static_cast<std::size_t>(s.grid_->grid.cells());
    for (ProbabilityMap& m : s.maps_) {
      map_state(ar, m);
      if (m.tp_.size() != cells || m.flags_.size() != cells || m.confirm_.size() != cells)
        throw Error("checkpoint: map size does not match the grid");
      for (std::int32_t c : m.touched_)
        if (c < 0 || static_cast<std::size_t>(c) >= cells) throw Error("checkpoint: bad cell index");
      m.set_stage(m.stage_);  // recompute γ from TP, flags and stage
    }
    ar& s.found_;
    if (s.found_.size() != n) throw Error("checkpoint: found lists do not match the UAV count");
    for (const auto& f : s.found_)
      for (std::int32_t c : f)
        if (c < 0 || static_cast<std::size_t>(c) >= cells) throw Error("checkpoint: bad cell index");
    std::size_t nd = 0;
    ar& nd;
    if (nd > cells) throw Error("checkpoint: implausible declaration count");
    s.declarations_.resize(nd);
    for (Declaration& d : s.declarations_) {
      ar& d.step& d.uav& d.cell;
      point(ar, d.position);
      if (d.cell < 0 || static_cast<std::size_t>(d.cell) >= cells) throw Error("checkpoint: bad cell index");
      s.declared_[d.cell] = 1;
    }
    return s;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(std::string("checkpoint: damaged archive: ") + e.what());
  }
}

void Swarm::save(std::ostream& out) const { CheckpointAccess::save(*this, out); }

Swarm Swarm::restore(std::shared_ptr<const Transform> map, std::istream& in) {
  return CheckpointAccess::restore(std::move(map), in);
}

void Swarm::save_file(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path + ": cannot write checkpoint");
    save(out);
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw Error(path + ": write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw Error(path + ": cannot rename checkpoint into place: " + ec.message());
  }
}

Swarm Swarm::restore_file(std::shared_ptr<const Transform> map, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open checkpoint");
  try {
    return restore(std::move(map), in);
  } catch (const Error& e) {
    std::string m = e.what();
    if (m.rfind("checkpoint:", 0) == 0) m = path + m.substr(10);
    throw Error(m);
  }
}

}  // namespace diffeomap::runtime
