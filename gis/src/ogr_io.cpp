// GeoPackage / Shapefile import and export through the GDAL/OGR C API (ogr_io.hpp). Reading turns every
// feature into a GeoJSON feature (geometry reprojected to WGS84, fields as properties) and hands the
// collection to the GeoJSON reader, so both paths share one set of rules; writing goes the other way
// from to_geojson.
#include "kestrel/gis/ogr_io.hpp"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal.h>
#include <ogr_api.h>
#include <ogr_srs_api.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <system_error>

#include "kestrel/gis/import.hpp"

namespace kestrel::gis {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Shapefile field names have at most 10 characters.
const std::map<std::string, std::string>& short_names() {
  static const std::map<std::string, std::string> m = {
      {"lanes_forward", "lanes_fwd"}, {"lanes_backward", "lanes_bwd"}, {"maxspeed_kmh", "maxspd_kmh"}};
  return m;
}
std::string full_name(const std::string& field) {
  static const std::map<std::string, std::string> m = {
      {"lanes_fwd", "lanes_forward"},  {"lanes_forw", "lanes_forward"},  {"lanes_bwd", "lanes_backward"},
      {"lanes_back", "lanes_backward"}, {"maxspd_kmh", "maxspeed_kmh"}, {"maxspeed_k", "maxspeed_kmh"}};
  const std::string l = lower(field);
  auto it = m.find(l);
  return it == m.end() ? field : it->second;
}

// GDAL's own messages go to the error text, not to stderr.
struct QuietErrors {
  QuietErrors() {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietErrors() { CPLPopErrorHandler(); }
  static std::string last() {
    const char* m = CPLGetLastErrorMsg();
    return m && *m ? std::string(": ") + m : std::string();
  }
};

struct SrsDeleter {
  void operator()(void* s) const { OSRDestroySpatialReference(static_cast<OGRSpatialReferenceH>(s)); }
};
using Srs = std::unique_ptr<void, SrsDeleter>;

Srs wgs84() {
  Srs s(OSRNewSpatialReference(nullptr));
  OSRImportFromEPSG(static_cast<OGRSpatialReferenceH>(s.get()), 4326);
  OSRSetAxisMappingStrategy(static_cast<OGRSpatialReferenceH>(s.get()), OAMS_TRADITIONAL_GIS_ORDER);  // lon, lat
  return s;
}

void init() {
  static const bool once = [] {
    GDALAllRegister();
    return true;
  }();
  (void)once;
}

json field_value(OGRFeatureH f, int k, OGRFieldDefnH fd) {
  if (!OGR_F_IsFieldSetAndNotNull(f, k)) return nullptr;
  switch (OGR_Fld_GetType(fd)) {
    case OFTInteger:
      if (OGR_Fld_GetSubType(fd) == OFSTBoolean) return OGR_F_GetFieldAsInteger(f, k) != 0;
      return OGR_F_GetFieldAsInteger(f, k);
    case OFTInteger64: return OGR_F_GetFieldAsInteger64(f, k);
    case OFTReal: return OGR_F_GetFieldAsDouble(f, k);
    default: return OGR_F_GetFieldAsString(f, k);
  }
}

// One layer's features appended to `features` as GeoJSON.
void read_layer(OGRLayerH layer, const std::string& path, json& features, ImportReport& report) {
  const std::string lname = OGR_L_GetName(layer);
  OGRSpatialReferenceH src = OGR_L_GetSpatialRef(layer);
  const Srs dst = wgs84();
  OGRCoordinateTransformationH ct = nullptr;
  if (src && !OSRIsSame(src, static_cast<OGRSpatialReferenceH>(dst.get()))) {
    Srs from(OSRClone(src));
    OSRSetAxisMappingStrategy(static_cast<OGRSpatialReferenceH>(from.get()), OAMS_TRADITIONAL_GIS_ORDER);
    ct = OCTNewCoordinateTransformation(static_cast<OGRSpatialReferenceH>(from.get()),
                                        static_cast<OGRSpatialReferenceH>(dst.get()));
    if (!ct) throw GisError(path + ": layer " + lname + ": no transformation of its CRS to WGS84" + QuietErrors::last());
  }
  OGRFeatureDefnH defn = OGR_L_GetLayerDefn(layer);
  const int nfields = OGR_FD_GetFieldCount(defn);
  OGR_L_ResetReading(layer);
  OGRFeatureH f;
  while ((f = OGR_L_GetNextFeature(layer)) != nullptr) {
    json props = json::object();
    for (int k = 0; k < nfields; ++k) {
      OGRFieldDefnH fd = OGR_FD_GetFieldDefn(defn, k);
      props[full_name(OGR_Fld_GetNameRef(fd))] = field_value(f, k, fd);
    }
    OGRGeometryH g = OGR_F_GetGeometryRef(f);
    if (!g) {
      report.warn(path + ": layer " + lname + ": feature " + std::to_string(OGR_F_GetFID(f)) + " without geometry, skipped");
      ++report.skipped;
      OGR_F_Destroy(f);
      continue;
    }
    OGRGeometryH c = OGR_G_Clone(g);
    OGR_G_FlattenTo2D(c);
    if (ct && OGR_G_Transform(c, ct) != OGRERR_NONE) {
      const std::string what = path + ": layer " + lname + ": feature " + std::to_string(OGR_F_GetFID(f)) +
                               ": cannot reproject to WGS84" + QuietErrors::last();
      OGR_G_DestroyGeometry(c);
      OGR_F_Destroy(f);
      OCTDestroyCoordinateTransformation(ct);
      throw GisError(what);
    }
    // A MultiLineString is one road per part.
    std::vector<OGRGeometryH> parts;
    const bool multi = wkbFlatten(OGR_G_GetGeometryType(c)) == wkbMultiLineString;
    if (multi) {
      for (int i = 0; i < OGR_G_GetGeometryCount(c); ++i) parts.push_back(OGR_G_GetGeometryRef(c, i));
    } else {
      parts.push_back(c);
    }
    for (std::size_t i = 0; i < parts.size(); ++i) {
      char* text = OGR_G_ExportToJson(parts[i]);
      json feature = {{"type", "Feature"}, {"geometry", json::parse(text ? text : "null")}, {"properties", props}};
      CPLFree(text);
      if (multi && parts.size() > 1 && props.contains("id") && props["id"].is_string())
        feature["properties"]["id"] = props["id"].get<std::string>() + "." + std::to_string(i + 1);
      features.push_back(std::move(feature));
    }
    OGR_G_DestroyGeometry(c);
    OGR_F_Destroy(f);
  }
  if (ct) OCTDestroyCoordinateTransformation(ct);
}

OGRFieldType field_type(const json& v, OGRFieldSubType& sub) {
  sub = OFSTNone;
  if (v.is_boolean()) {
    sub = OFSTBoolean;
    return OFTInteger;
  }
  if (v.is_number_integer()) return OFTInteger64;
  if (v.is_number()) return OFTReal;
  return OFTString;
}

// One layer of `features` (those whose geometry type is `type`), fields from the union of their
// properties in order of first appearance.
void write_layer(GDALDatasetH ds, const char* name, OGRwkbGeometryType type, const std::vector<const json*>& features,
                 bool shapefile, const std::string& path) {
  const Srs srs = wgs84();
  OGRLayerH layer = GDALDatasetCreateLayer(ds, name, static_cast<OGRSpatialReferenceH>(srs.get()), type, nullptr);
  if (!layer) throw GisError(path + ": cannot create layer " + name + QuietErrors::last());
  std::vector<std::pair<std::string, std::string>> fields;  // property, field name
  for (const json* f : features) {
    for (const auto& [key, v] : (*f)["properties"].items()) {
      if (std::any_of(fields.begin(), fields.end(), [&](const auto& p) { return p.first == key; }) || v.is_null()) continue;
      std::string fname = key;
      if (shapefile)
        if (auto it = short_names().find(key); it != short_names().end()) fname = it->second;
      OGRFieldSubType sub;
      OGRFieldType t = field_type(v, sub);
      OGRFieldDefnH fd = OGR_Fld_Create(fname.c_str(), t);
      OGR_Fld_SetSubType(fd, sub);
      if (OGR_L_CreateField(layer, fd, TRUE) != OGRERR_NONE) {
        OGR_Fld_Destroy(fd);
        throw GisError(path + ": cannot create field " + fname + QuietErrors::last());
      }
      OGR_Fld_Destroy(fd);
      fields.push_back({key, fname});
    }
  }
  OGRFeatureDefnH defn = OGR_L_GetLayerDefn(layer);
  for (const json* f : features) {
    OGRFeatureH out = OGR_F_Create(defn);
    for (const auto& [key, fname] : fields) {
      const json& props = (*f)["properties"];
      auto it = props.find(key);
      if (it == props.end() || it->is_null()) continue;
      const int k = OGR_F_GetFieldIndex(out, fname.c_str());
      if (it->is_boolean()) OGR_F_SetFieldInteger(out, k, it->get<bool>() ? 1 : 0);
      else if (it->is_number_integer()) OGR_F_SetFieldInteger64(out, k, it->get<long long>());
      else if (it->is_number()) OGR_F_SetFieldDouble(out, k, it->get<double>());
      else OGR_F_SetFieldString(out, k, it->is_string() ? it->get<std::string>().c_str() : it->dump().c_str());
    }
    OGRGeometryH g = OGR_G_CreateGeometryFromJson((*f)["geometry"].dump().c_str());
    if (g) OGR_F_SetGeometryDirectly(out, g);
    const OGRErr err = OGR_L_CreateFeature(layer, out);
    OGR_F_Destroy(out);
    if (err != OGRERR_NONE) throw GisError(path + ": cannot write a feature of layer " + name + QuietErrors::last());
  }
}

}  // namespace

bool is_ogr_path(const std::string& path) {
  const std::string l = lower(path);
  if (l.ends_with(".gpkg") || l.ends_with(".shp")) return true;
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return false;
  for (const auto& e : fs::directory_iterator(path, ec))
    if (lower(e.path().extension().string()) == ".shp") return true;
  return false;
}

void read_ogr(const std::string& path, RoadNetworkBuilder& builder, ImportReport& report) {
  init();
  QuietErrors quiet;
  GDALDatasetH ds = GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr);
  if (!ds) throw GisError(path + ": not a vector dataset GDAL/OGR can open (expected a GeoPackage or Shapefile)" + QuietErrors::last());
  json fc = {{"type", "FeatureCollection"}, {"features", json::array()}};
  try {
    for (int i = 0; i < GDALDatasetGetLayerCount(ds); ++i) read_layer(GDALDatasetGetLayer(ds, i), path, fc["features"], report);
  } catch (...) {
    GDALClose(ds);
    throw;
  }
  GDALClose(ds);
  read_geojson_text(fc.dump(), path, builder, report);
}

void write_ogr(const RoadNetwork& net, const std::string& path, OgrFormat format) {
  init();
  QuietErrors quiet;
  const json doc = json::parse(to_geojson(net));
  std::vector<const json*> roads, crossings;
  for (const auto& f : doc["features"]) (f["geometry"]["type"] == "Polygon" ? crossings : roads).push_back(&f);
  const bool shp = format == OgrFormat::shapefile;
  const std::string tmp = path + ".partial";
  std::error_code ec;
  fs::remove_all(tmp, ec);
  if (shp) {
    // Replace an existing directory only if it is one this function wrote.
    if (fs::exists(path, ec)) {
      if (!fs::is_directory(path, ec)) throw GisError(path + ": exists and is not a directory; refusing to replace it");
      for (const auto& e : fs::directory_iterator(path, ec)) {
        const std::string stem = e.path().stem().string();
        if (stem != "roads" && stem != "crossings")
          throw GisError(path + ": holds " + e.path().filename().string() +
                         ", not only a Kestrel export (roads.*, crossings.*); refusing to replace it");
      }
    }
    fs::create_directories(tmp, ec);
    if (ec) throw GisError(tmp + ": cannot create the directory: " + ec.message());
  }
  GDALDriverH drv = GDALGetDriverByName(shp ? "ESRI Shapefile" : "GPKG");
  if (!drv) throw GisError(path + ": GDAL has no " + (shp ? "ESRI Shapefile" : "GPKG") + " driver");
  GDALDatasetH ds = GDALCreate(drv, tmp.c_str(), 0, 0, 0, GDT_Unknown, nullptr);
  if (!ds) throw GisError(tmp + ": cannot create" + QuietErrors::last());
  try {
    GDALDatasetStartTransaction(ds, FALSE);
    write_layer(ds, "roads", wkbLineString, roads, shp, path);
    if (!crossings.empty() || !shp) write_layer(ds, "crossings", wkbPolygon, crossings, shp, path);
    GDALDatasetCommitTransaction(ds);
  } catch (...) {
    GDALClose(ds);
    fs::remove_all(tmp, ec);
    throw;
  }
  CPLErrorReset();
  GDALClose(ds);  // (void in GDAL 3.6: a failed flush shows as the last error)
  if (CPLGetLastErrorType() >= CE_Failure) {
    const std::string what = tmp + ": writing failed" + QuietErrors::last();
    fs::remove_all(tmp, ec);
    throw GisError(what);
  }
  if (shp) fs::remove_all(path, ec);
  fs::rename(tmp, path, ec);
  if (ec) throw GisError(path + ": cannot rename " + tmp + " to it: " + ec.message());
}

}  // namespace kestrel::gis
