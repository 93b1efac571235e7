#include "core/seabed/display_alpha.hpp"

#include <algorithm>
#include <cmath>

namespace echotwin::core {

double display_alpha_percent(double sb_db) {
  if (!(sb_db == sb_db)) return 100.0;  // NaN: show nothing rather than a made-up shade
  // Clamp the exponent so very weak returns saturate at fully transparent without overflow.
  const double e = std::min(display_alpha_c0 + display_alpha_c1_per_db * sb_db, std::log(100.0));
  return std::clamp(std::exp(e), 0.0, 100.0);
}

}  // namespace echotwin::core
