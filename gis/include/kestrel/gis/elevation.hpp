// Ground models for pixel geolocation: flat ground at a given altitude (the default) or an
// elevation grid (ESRI ASCII grid or GeoTIFF, in WGS84 degrees or a UTM zone), with ray-terrain
// intersection.
// Heights are in the same vertical datum as the rays' origins (the caller's choice; Kestrel uses
// metres above the WGS84 ellipsoid unless a mission says otherwise).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kestrel/gis/geodesy.hpp"

namespace kestrel::gis {

class GroundModel {
 public:
  virtual ~GroundModel() = default;
  /// Ground height at a position, or nullopt outside the model / on no-data cells.
  virtual std::optional<double> height_m(double lat_deg, double lon_deg) const = 0;
  /// First intersection of the ray from `origin` along `direction` (NED, at the origin; need not be
  /// unit) with the ground, within max_range_m; nullopt when the ray does not reach the ground
  /// (points up, leaves the grid, or starts below ground).
  std::optional<LatLonAlt> intersect(const LatLonAlt& origin, const Ned& direction, double max_range_m = 10000) const;
  /// Step used when marching along a ray (about half a grid cell).
  virtual double ray_step_m() const = 0;
};

/// Flat ground at a constant altitude (0 by default).
class FlatGround final : public GroundModel {
 public:
  explicit FlatGround(double alt_m = 0) : alt_m_(alt_m) {}
  std::optional<double> height_m(double, double) const override { return alt_m_; }
  double ray_step_m() const override { return 50.0; }

 private:
  double alt_m_;
};

/// How a grid's x/y are to be read.
struct GridCrs {
  int utm_zone = 0;  ///< 0: x = longitude, y = latitude in degrees; 1..60: UTM easting/northing
  bool north = true;
};

/// A regular elevation grid, bilinear between cell centres.
class ElevationGrid final : public GroundModel {
 public:
  /// ESRI ASCII grid (ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter, cellsize,
  /// [NODATA_value], then rows north to south). Throws GisError (from road_network.hpp) naming the
  /// file and line on bad input.
  static ElevationGrid load_esri_ascii(const std::string& path, GridCrs crs = {});
  static ElevationGrid parse_esri_ascii(const std::string& text, const std::string& source, GridCrs crs = {});
  /// Single-band GeoTIFF (libgeotiff): strips of 8/16/32-bit integers or 32/64-bit floats, in
  /// geographic WGS84 degrees or a WGS84 UTM zone (EPSG 326xx/327xx); `nodata` marks no-data cells
  /// (GeoTIFF has no standard tag for it). Throws GisError naming the file and what is unsupported.
  static ElevationGrid load_geotiff(const std::string& path, std::optional<double> nodata = std::nullopt);
  /// By extension: `.asc` (ESRI ASCII, degrees unless `crs` says otherwise), `.tif`/`.tiff`.
  static ElevationGrid load(const std::string& path, GridCrs crs = {});

  std::optional<double> height_m(double lat_deg, double lon_deg) const override;
  double ray_step_m() const override { return step_m_; }
  int cols() const { return ncols_; }
  int rows() const { return nrows_; }

 private:
  int ncols_ = 0, nrows_ = 0;
  double x0_ = 0, y0_ = 0;  // centre of the south-west cell
  double cell_ = 1;
  double nodata_ = -9999;
  bool has_nodata_ = false;
  double step_m_ = 1;
  GridCrs crs_;
  std::vector<float> z_;  // row-major, row 0 = south
};

}  // namespace kestrel::gis
