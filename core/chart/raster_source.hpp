#pragma once
// A bathymetry grid read through GDAL: GeoTIFF, GEBCO-style NetCDF (NETCDF:file:var), BAG, or any
// raster GDAL opens, in any CRS (queries are transformed from WGS 84). The band is read into
// memory at load; a query is a bilinear blend of the four surrounding pixel centres.

#include <array>
#include <memory>
#include <optional>
#include <string>

#include "core/chart/depth_source.hpp"

namespace echotwin::core {

/// How the grid's values relate to depth below chart datum.
enum class GridSign {
  elevation_up,  ///< GEBCO, BAG: metres up, negative below the datum
  depth_down,    ///< metres down, positive below the datum
};

struct RasterOptions {
  GridSign sign = GridSign::elevation_up;
  int band = 1;
  std::string sediment;  ///< reported for every covered point; empty = unknown
  /// Added to every depth (m): the datum of the grid minus chart datum, e.g. MSL above LAT for
  /// a GEBCO grid used with a tide table on LAT.
  double datum_offset_m = 0.0;
  /// The most memory the grid may hold (bytes, 4 per cell), checked against its declared size
  /// before anything is read: a file of a few kB may declare a grid of gigabytes (a sparse
  /// GeoTIFF). Lowered further to half the memory the process may still take (MemAvailable,
  /// RLIMIT_AS, RLIMIT_DATA). Default 64 MiB: 16 Mi cells, a 4096 x 4096 grid: a 2 m survey of
  /// 8 km square, or GEBCO's 15 arc-second grid over 17 x 17 degrees, more than a ship's sailing
  /// area at once; and every ship of a daemon holds its own copy (50 ships of one 244 MiB grid
  /// were 12 GiB). A larger grid is a choice: max_memory_mb in the chart's entry.
  double max_memory_bytes = 64.0 * 1024 * 1024;
};

class RasterSource final : public DepthSource {
 public:
  /// @param[in] gdal_name a file path, or a GDAL name such as NETCDF:"file.nc":elevation.
  /// Throws ChartError naming the path: missing file, not a raster, several subdatasets and none
  /// named, no CRS, no geotransform, missing band, not a regular file (a FIFO), or too large to
  /// hold (RasterOptions::max_memory_bytes).
  explicit RasterSource(const std::string& gdal_name, RasterOptions options = {});
  ~RasterSource() override;
  RasterSource(const RasterSource&) = delete;
  RasterSource& operator=(const RasterSource&) = delete;

  std::optional<ChartSample> sample(GeoPoint p) const override;
  std::optional<ChartSample> sample_without_slope(GeoPoint p) const override;
  std::string name() const override;
  std::vector<std::string> sediments() const override;

  /// The raw value (the file's sign) bilinearly interpolated at p; nullopt when the 2x2
  /// neighbourhood leaves the grid or touches NoData.
  std::optional<double> value_at(GeoPoint p) const;
  /// Depth below chart datum of the four pixel centres around p (m), in the order
  /// (x0,y0), (x0+1,y0), (x0,y0+1), (x0+1,y0+1).
  std::optional<std::array<double, 4>> neighbour_depths_m(GeoPoint p) const;
  int width() const;
  int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echotwin::core
