#include "core/chart/gdal_util.hpp"

#include <mutex>

#include <cpl_error.h>
#include <gdal.h>

namespace echotwin::core::gdal {

void ensure_registered() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

QuietErrors::QuietErrors() {
  CPLPushErrorHandler(CPLQuietErrorHandler);
  CPLErrorReset();
}
QuietErrors::~QuietErrors() { CPLPopErrorHandler(); }
std::string QuietErrors::last() const {
  const char* m = CPLGetLastErrorMsg();
  return m ? std::string(m) : std::string();
}

std::string file_part(const std::string& gdal_name) {
  // NETCDF:file:var or NETCDF:"file":var (GDAL's netCDF subdataset syntax).
  const std::string prefix = "NETCDF:";
  if (gdal_name.rfind(prefix, 0) != 0) return gdal_name;
  std::string rest = gdal_name.substr(prefix.size());
  if (!rest.empty() && rest.front() == '"') {
    const auto close = rest.find('"', 1);
    return close == std::string::npos ? rest.substr(1) : rest.substr(1, close - 1);
  }
  const auto colon = rest.rfind(':');
  return colon == std::string::npos ? rest : rest.substr(0, colon);
}

}  // namespace echotwin::core::gdal
