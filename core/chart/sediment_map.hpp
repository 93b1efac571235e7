#pragma once
// S-57 SBDARE NATSUR (nature of surface) codes to the seabed catalogue's sediment names.
// Codes from IHO S-57 Appendix A (GDAL's s57expectedinput.csv, attribute 113). The catalogue
// names are those of the seed's Jackson table (core/seabed, issue 4) as the synthetic world uses them.

#include <string>

namespace echotwin::core {

/// Our mapping (a choice, documented in docs/charts.md): mud has no row of its own in the seed's
/// table, and silt ("mucky") is its nearest; hard or coarse grounds without a row go to rock or
/// to sand-gravel by grain size. Empty for codes with no sensible seabed class.
inline std::string sediment_for_natsur(int natsur) {
  switch (natsur) {
    case 1: return "silt";          // mud
    case 2: return "clay";          // clay
    case 3: return "silt";          // silt
    case 4: return "medium-sand";   // sand
    case 5: return "rock";          // stone
    case 6: return "sand-gravel";   // gravel
    case 7: return "sand-gravel";   // pebbles
    case 8: return "apl-cobble";    // cobbles (TR 9407 Table 2 row)
    case 9: return "rock";          // rock
    case 11: return "rock";         // lava
    case 14: return "rock";         // coral
    case 17: return "sand-gravel";  // shells
    case 18: return "rock";         // boulder
    default: return "";
  }
}

}  // namespace echotwin::core
