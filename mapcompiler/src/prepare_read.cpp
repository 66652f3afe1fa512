// `prepare`'s readers: any GDAL/OGR vector file, and ROS map_server occupancy grids (YAML + a
// PGM/PNG image read through GDAL, polygonised with GDALPolygonize).
#include <gdal_alg.h>
#include <gdal_priv.h>
#include <ogr_geometry.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>
#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>

#include "diffeomap/error.hpp"
#include "diffeomap/formats/io.hpp"
#include "diffeomap/text.hpp"
#include "prepare_internal.hpp"

namespace diffeomap::mapcompiler::detail {
namespace {

using Fields = std::vector<std::pair<std::string, std::string>>;

/// The height tags read when no --height-field is given, in order of preference.
const char* const kHeightFields[] = {"height", "height_m", "building:height"};
/// How many unparsable height values the report names.
constexpr size_t kBadHeightExamples = 5;

/// GDAL reports through a global handler; this keeps it quiet while we read and gives the last
/// error back for our one-line messages.
struct QuietGdal {
  QuietGdal() {
    GDALAllRegister();
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietGdal() { CPLPopErrorHandler(); }
  static std::string last_error() {
    std::string m = CPLGetLastErrorMsg();
    std::replace(m.begin(), m.end(), '\n', ' ');
    return m.empty() ? "GDAL gave no reason" : m;
  }
};

/// The first byte that is not valid UTF-8, or npos.
size_t first_invalid_utf8(const std::string& s) {
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = s[i];
    const int n = c < 0x80 ? 0 : (c >> 5) == 0x6 ? 1 : (c >> 4) == 0xE ? 2 : (c >> 3) == 0x1E ? 3 : -1;
    if (n < 0 || i + n >= s.size() + (n == 0 ? 1 : 0)) return i;
    for (int k = 1; k <= n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return i;
    i += n + 1;
  }
  return std::string::npos;
}

/// OSM's hstore column: "key"=>"value","key2"=>"value2".
void append_other_tags(const std::string& hstore, Fields& fields) {
  size_t i = 0;
  auto quoted = [&](std::string& out) {
    const size_t a = hstore.find('"', i);
    if (a == std::string::npos) return false;
    out.clear();
    size_t k = a + 1;
    for (; k < hstore.size() && hstore[k] != '"'; ++k) {
      if (hstore[k] == '\\' && k + 1 < hstore.size()) ++k;
      out += hstore[k];
    }
    i = k + 1;
    return k < hstore.size();
  };
  std::string key, value;
  while (quoted(key) && quoted(value)) fields.emplace_back(key, value);
}

Fields fields_of(const OGRFeature& f) {
  Fields fields;
  for (int i = 0; i < f.GetFieldCount(); ++i) {
    if (!f.IsFieldSetAndNotNull(i)) continue;
    const std::string name = f.GetFieldDefnRef(i)->GetNameRef();
    const std::string value = f.GetFieldAsString(i);
    if (name == "other_tags") append_other_tags(value, fields);
    else fields.emplace_back(name, value);
  }
  return fields;
}

const std::string* field(const Fields& fields, const std::string& name) {
  for (const auto& [k, v] : fields)
    if (k == name) return &v;
  return nullptr;
}

/// A ring, open (no closing point), without repeated consecutive vertices; unclosed rings
/// (clipped OSM extracts) are closed by their last edge.
Ring ring_of(const OGRLinearRing& r) {
  Ring ring;
  for (int i = 0; i < r.getNumPoints(); ++i) {
    const Point2 p(r.getX(i), r.getY(i));
    if (ring.empty() || p != ring.back()) ring.push_back(p);
  }
  while (ring.size() > 1 && ring.front() == ring.back()) ring.pop_back();
  return ring;
}

/// The polygons of a geometry (curves linearised, collections walked); counts the rest.
void collect_polygons(const OGRGeometry* g, std::vector<std::vector<Ring>>& out, PrepareReport& report) {
  if (!g || g->IsEmpty()) {
    ++report.empty_skipped;
    return;
  }
  const OGRwkbGeometryType type = wkbFlatten(g->getGeometryType());
  if (OGR_GT_IsCurve(type) || type == wkbMultiLineString || type == wkbMultiCurve) {
    ++report.lines_skipped;
  } else if (type == wkbPoint || type == wkbMultiPoint) {
    ++report.points_skipped;
  } else if (type == wkbPolygon) {
    const auto* p = g->toPolygon();
    std::vector<Ring> rings{ring_of(*p->getExteriorRing())};
    if (rings[0].size() < 3) {  // a degenerate way: fewer than three distinct vertices
      ++report.empty_skipped;
      return;
    }
    for (int k = 0; k < p->getNumInteriorRings(); ++k)
      if (Ring hole = ring_of(*p->getInteriorRing(k)); hole.size() >= 3) rings.push_back(std::move(hole));
    out.push_back(std::move(rings));
  } else if (type == wkbCurvePolygon || type == wkbMultiSurface || type == wkbPolyhedralSurface ||
             type == wkbTIN || type == wkbTriangle) {
    std::unique_ptr<OGRGeometry> linear(g->getLinearGeometry());
    if (wkbFlatten(linear->getGeometryType()) == type) ++report.empty_skipped;  // no linear form
    else collect_polygons(linear.get(), out, report);
  } else if (OGR_GT_IsSubClassOf(type, wkbGeometryCollection)) {
    for (const auto* part : *g->toGeometryCollection()) collect_polygons(part, out, report);
  } else {
    ++report.empty_skipped;
  }
}

/// The transformation of a layer's coordinates to WGS84 lon/lat, or none when they already are.
std::unique_ptr<OGRCoordinateTransformation> to_wgs84(const OGRSpatialReference* srs, const std::string& path) {
  if (!srs) return nullptr;
  OGRSpatialReference wgs84;
  wgs84.importFromEPSG(4326);
  wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  if (srs->IsGeographic() && srs->IsSame(&wgs84)) return nullptr;
  std::unique_ptr<OGRCoordinateTransformation> t(OGRCreateCoordinateTransformation(srs, &wgs84));
  if (!t) throw Error(path + ": cannot transform its coordinate reference system to WGS84 lon/lat: " + QuietGdal::last_error());
  return t;
}

/// GeoJSON only: refuses text that is not UTF-8, and returns the "projection_origin" that our
/// own writers put there (GDAL does not read it), so that a prepared file prepares in its frame.
std::optional<formats::LonLat> check_geojson_text(const std::string& path, GDALDataset& ds) {
  const std::string driver = ds.GetDriverName();
  if (driver != "GeoJSON") return std::nullopt;
  const std::string text = formats::read_file(path);
  const size_t bad = first_invalid_utf8(text);
  if (bad != std::string::npos)
    throw Error(path + ": byte " + std::to_string(bad) +
                ": not valid UTF-8 (JSON text must be UTF-8, RFC 8259); convert it first, e.g. "
                "iconv -f latin1 -t utf-8");
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
  if (!doc.is_object()) return std::nullopt;
  const auto o = doc.find("projection_origin");
  if (o == doc.end() || !o->is_array() || o->size() != 2 || !(*o)[0].is_number() || !(*o)[1].is_number())
    return std::nullopt;
  return formats::LonLat{(*o)[0].get<double>(), (*o)[1].get<double>()};
}

std::string role_of(const Fields& fields, const std::string& path, int feature) {
  const std::string* role = field(fields, "role");
  if (!role || *role == "obstacle") return "obstacle";
  if (*role == "region") return "region";
  (void)path;
  (void)feature;
  return "obstacle";  // other roles (OSM relation members' "outer", ...) are obstacles
}

}  // namespace

ParsedHeight height_from_fields(const Fields& fields, const HeightFilter& filter) {
  std::vector<std::string> names;
  if (!filter.height_field.empty()) names.push_back(filter.height_field);
  else names.assign(std::begin(kHeightFields), std::end(kHeightFields));
  for (const auto& n : names)
    if (const std::string* v = field(fields, n)) return parse_height(*v);
  if (const std::string* levels = field(fields, "building:levels")) {
    ParsedHeight h = parse_height(*levels);
    if (h.metres) *h.metres *= filter.level_height_m;
    else h.problem = "building:levels " + h.problem;
    return h;
  }
  return {std::nullopt, ""};
}

SourceData read_vector(const std::string& path, const PrepareOptions& options, PrepareReport& report) {
  QuietGdal quiet;
  GDALDatasetUniquePtr ds(GDALDataset::Open(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY));
  if (!ds) throw Error(path + ": not a vector file GDAL can read (" + QuietGdal::last_error() + ")");
  SourceData data;
  data.projection_origin = check_geojson_text(path, *ds);
  data.kind = std::string("vector (GDAL driver ") + ds->GetDriverName() + ")";
  data.geographic = !options.planar_units;
  if (options.planar_units) data.units = *options.planar_units;
  const bool osm = std::string(ds->GetDriverName()) == "OSM";

  // Which layers: --layer, or all of them. The attribute filter must apply to each layer read.
  std::vector<OGRLayer*> layers;
  for (auto* layer : ds->GetLayers()) {
    if (!options.layer.empty() && options.layer != layer->GetName()) continue;
    if (!options.where.empty() && layer->SetAttributeFilter(options.where.c_str()) != OGRERR_NONE) {
      if (!options.layer.empty())
        throw Error(path + ": layer " + options.layer + ": --where \"" + options.where + "\": " + QuietGdal::last_error());
      continue;  // a layer without the filter's fields (OSM's points layer for "building ...")
    }
    layers.push_back(layer);
  }
  if (layers.empty()) {
    std::string names;
    for (auto* layer : ds->GetLayers()) names += std::string(names.empty() ? "" : ", ") + layer->GetName();
    throw Error(path + ": " +
                (!options.layer.empty() ? "no layer named \"" + options.layer + "\" (layers: " + names + ")"
                                        : "--where \"" + options.where + "\" applies to no layer (" +
                                              QuietGdal::last_error() + ")"));
  }

  int feature_index = 0;
  for (auto* layer : layers) {
    std::unique_ptr<OGRCoordinateTransformation> transform;
    if (!options.planar_units) transform = to_wgs84(layer->GetSpatialRef(), path);
    layer->ResetReading();
    // OSM files are read interleaved by the driver; one layer at a time works but rereads the
    // file, which is fine for the exports prepare is for.
    for (auto& f : *layer) {
      const int index = feature_index++;
      ++report.features_read;
      const Fields fields = fields_of(*f);
      std::vector<std::vector<Ring>> polys;
      std::unique_ptr<OGRGeometry> g(f->StealGeometry());
      if (g && transform && g->transform(transform.get()) != OGRERR_NONE)
        throw Error(path + ": feature " + std::to_string(index) + ": cannot reproject to WGS84: " +
                    QuietGdal::last_error());
      collect_polygons(g.get(), polys, report);
      if (polys.empty()) continue;
      const std::string role = role_of(fields, path, index);
      const std::string* name = field(fields, "name");
      if (role == "region") {
        if (data.region)
          throw Error(path + ": feature " + std::to_string(index) + ": more than one region (the first is feature " +
                      std::to_string(data.region->feature) + ")");
        data.region = SourcePolygon{polys.front(), index, name ? *name : "", std::nullopt, false};
        continue;
      }
      const ParsedHeight h = height_from_fields(fields, options.height);
      for (auto& rings : polys) {
        SourcePolygon p{std::move(rings), index, name ? *name : "", h.metres, !h.problem.empty()};
        data.obstacles.push_back(std::move(p));
      }
      if (!h.problem.empty()) {
        ++report.height_bad_values;
        if (report.height_bad_examples.size() < kBadHeightExamples) {
          std::string shown;
          for (const auto& n : {options.height.height_field, std::string("height"), std::string("height_m"),
                                std::string("building:height"), std::string("building:levels")})
            if (!n.empty() && field(fields, n)) {
              shown = n + " \"" + *field(fields, n) + "\"";
              break;
            }
          report.height_bad_examples.push_back("feature " + std::to_string(index) + ": " + shown + " (" + h.problem + ")");
        }
      }
    }
  }
  (void)osm;
  report.polygons_read = static_cast<int>(data.obstacles.size());
  return data;
}

namespace {

/// A ROS map_server map description (http://wiki.ros.org/map_server#YAML_format).
struct GridSpec {
  std::string image;
  double resolution = 0.0;
  double origin_x = 0.0, origin_y = 0.0, yaw = 0.0;
  bool negate = false;
  double occupied_thresh = 0.65, free_thresh = 0.196;
};

GridSpec read_grid_spec(const std::string& yaml_path) {
  YAML::Node y;
  try {
    y = YAML::LoadFile(yaml_path);
  } catch (const YAML::Exception& e) {
    throw Error(yaml_path + ": line " + std::to_string(e.mark.line + 1) + ": not a map_server YAML (" + e.msg + ")");
  }
  auto need = [&](const char* key) {
    if (!y[key]) throw Error(yaml_path + ": map_server YAML has no \"" + std::string(key) + "\"");
    return y[key];
  };
  GridSpec g;
  try {
    g.image = need("image").as<std::string>();
    g.resolution = need("resolution").as<double>();
    const auto origin = need("origin");
    if (!origin.IsSequence() || origin.size() < 2) throw Error(yaml_path + ": \"origin\" must be [x, y, yaw]");
    g.origin_x = origin[0].as<double>();
    g.origin_y = origin[1].as<double>();
    if (origin.size() > 2) g.yaw = origin[2].as<double>();
    if (y["negate"]) g.negate = y["negate"].as<int>() != 0;
    if (y["occupied_thresh"]) g.occupied_thresh = y["occupied_thresh"].as<double>();
    if (y["free_thresh"]) g.free_thresh = y["free_thresh"].as<double>();
    if (y["mode"] && y["mode"].as<std::string>() == "raw")
      throw Error(yaml_path + ": mode \"raw\" is not supported (trinary and scale are)");
  } catch (const YAML::Exception& e) {
    throw Error(yaml_path + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!(g.resolution > 0.0) || !std::isfinite(g.resolution))
    throw Error(yaml_path + ": \"resolution\" must be a positive number of metres per cell");
  if (!(g.free_thresh < g.occupied_thresh))
    throw Error(yaml_path + ": \"free_thresh\" must be below \"occupied_thresh\"");
  const std::filesystem::path img(g.image);
  if (img.is_relative()) g.image = (std::filesystem::path(yaml_path).parent_path() / img).string();
  return g;
}

enum class Cell : unsigned char { free = 0, occupied = 1, unknown = 2 };

/// The polygons of the cells where `mask` is set, in map coordinates (GDALPolygonize on a MEM
/// raster that carries the map's geotransform).
std::vector<std::vector<Ring>> polygonize(const std::vector<unsigned char>& mask, int width, int height,
                                          const double geotransform[6]) {
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDatasetUniquePtr raster(mem->Create("", width, height, 1, GDT_Byte, nullptr));
  raster->SetGeoTransform(const_cast<double*>(geotransform));
  GDALRasterBand* band = raster->GetRasterBand(1);
  if (band->RasterIO(GF_Write, 0, 0, width, height, const_cast<unsigned char*>(mask.data()), width, height, GDT_Byte,
                     0, 0) != CE_None)
    throw Error("occupancy grid: cannot write the mask raster: " + QuietGdal::last_error());
  GDALDriver* mem_vector = GetGDALDriverManager()->GetDriverByName("Memory");
  GDALDatasetUniquePtr vec(mem_vector->Create("", 0, 0, 0, GDT_Unknown, nullptr));
  OGRLayer* layer = vec->CreateLayer("cells", nullptr, wkbPolygon, nullptr);
  OGRFieldDefn value("value", OFTInteger);
  layer->CreateField(&value);
  // 4-connected: cells that touch only at a corner stay separate polygons, which the cleaning
  // then joins with its round closing (8-connected outlines would pinch at such corners).
  if (GDALPolygonize(band, band, layer, 0, nullptr, nullptr, nullptr) != CE_None)
    throw Error("occupancy grid: GDALPolygonize failed: " + QuietGdal::last_error());
  std::vector<std::vector<Ring>> out;
  PrepareReport unused;
  for (auto& f : *layer) collect_polygons(f->GetGeometryRef(), out, unused);
  return out;
}

}  // namespace

SourceData read_occupancy_grid(const std::string& yaml_path, const PrepareOptions& options, PrepareReport& report) {
  QuietGdal quiet;
  const GridSpec spec = read_grid_spec(yaml_path);
  GDALDatasetUniquePtr img(GDALDataset::Open(spec.image.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  if (!img) throw Error(yaml_path + ": image " + spec.image + ": cannot read (" + QuietGdal::last_error() + ")");
  const int w = img->GetRasterXSize(), h = img->GetRasterYSize();
  // A colour image is averaged over its colour bands, as map_server does; alpha is ignored.
  int colour_bands = img->GetRasterCount();
  if (colour_bands == 2 || colour_bands == 4) --colour_bands;
  std::vector<double> value(static_cast<size_t>(w) * h, 0.0);
  std::vector<float> row(static_cast<size_t>(w) * h);
  for (int b = 1; b <= colour_bands; ++b) {
    if (img->GetRasterBand(b)->RasterIO(GF_Read, 0, 0, w, h, row.data(), w, h, GDT_Float32, 0, 0) != CE_None)
      throw Error(yaml_path + ": image " + spec.image + ": cannot read band " + std::to_string(b));
    for (size_t i = 0; i < value.size(); ++i) value[i] += row[i] / colour_bands;
  }
  std::vector<Cell> cells(value.size());
  for (size_t i = 0; i < value.size(); ++i) {
    const double p = spec.negate ? value[i] / 255.0 : (255.0 - value[i]) / 255.0;
    cells[i] = p > spec.occupied_thresh ? Cell::occupied : p < spec.free_thresh ? Cell::free : Cell::unknown;
  }
  // Row 0 of the image is the top; the origin is the lower-left corner of the lower-left cell.
  const double c = std::cos(spec.yaw), s = std::sin(spec.yaw), r = spec.resolution;
  const double top_x = spec.origin_x - s * h * r, top_y = spec.origin_y + c * h * r;
  const double gt[6] = {top_x, c * r, s * r, top_y, s * r, -c * r};
  auto mask_of = [&](auto pred) {
    std::vector<unsigned char> m(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) m[i] = pred(cells[i]) ? 1 : 0;
    return m;
  };
  const auto known = polygonize(mask_of([](Cell x) { return x != Cell::unknown; }), w, h, gt);
  if (known.empty()) throw Error(yaml_path + ": the map has no known cells (every cell is unknown)");
  const auto largest = std::max_element(known.begin(), known.end(), [](const auto& a, const auto& b) {
    return std::abs(signed_area(a.front())) < std::abs(signed_area(b.front()));
  });
  SourceData data;
  data.kind = "occupancy grid (" + std::to_string(w) + " x " + std::to_string(h) + " cells of " +
              printf_string("%g", r) + " m)";
  data.geographic = false;
  data.units = formats::Units::m;
  data.pixel_m = r;
  data.region = SourcePolygon{{largest->front()}, 0, "known cells", std::nullopt, false};
  auto add = [&](const std::vector<std::vector<Ring>>& polys) {
    for (const auto& p : polys) data.obstacles.push_back(SourcePolygon{p, 0, "", std::nullopt, false});
  };
  add(polygonize(mask_of([](Cell x) { return x == Cell::occupied; }), w, h, gt));
  // Unknown cells inside the region are its outline's holes; those outside are not the region.
  if (options.unknown_cells == UnknownCells::obstacle)
    for (size_t k = 1; k < largest->size(); ++k) add({{(*largest)[k]}});
  report.features_read = 1;
  report.polygons_read = static_cast<int>(data.obstacles.size());
  return data;
}

}  // namespace diffeomap::mapcompiler::detail
