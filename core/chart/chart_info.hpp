#pragma once
// What a chart file holds and which parts echotwin uses, for `echotwin chart info`.

#include <string>

#include <nlohmann/json.hpp>

namespace echotwin::core {

/// Describes an S-57 cell (layers, feature counts, DSID datums) or a GDAL raster (driver, size,
/// CRS, geotransform, bands, subdatasets). Throws ChartError when GDAL cannot open it.
nlohmann::json describe_chart_file(const std::string& path);

}  // namespace echotwin::core
