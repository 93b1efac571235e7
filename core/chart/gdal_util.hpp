#pragma once
// GDAL set-up shared by the chart sources. No GDAL types here: GDAL stays in core/chart/*.cpp.

#include <string>

namespace echotwin::core::gdal {

/// Registers GDAL's drivers once per process.
void ensure_registered();

/// While alive, GDAL's errors are collected instead of printed to stderr; last() gives the most
/// recent message, so a ChartError can carry it.
class QuietErrors {
 public:
  QuietErrors();
  ~QuietErrors();
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;
  std::string last() const;
};

/// The path of a GDAL name, without a driver prefix like NETCDF:"file":var.
std::string file_part(const std::string& gdal_name);

}  // namespace echotwin::core::gdal
