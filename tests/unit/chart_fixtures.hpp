#pragma once
// The golden query table of tests/data/charts/expected_queries.csv (see its README).

#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace echotwin::test {

inline std::string chart_data(const std::string& name) { return std::string(ECHOTWIN_TEST_DATA) + "/charts/" + name; }

struct ExpectedQuery {
  double lat_deg = 0, lon_deg = 0;
  std::optional<double> drval1_m, drval2_m;
  int depare_count = 0;
  std::optional<int> natsur;
  std::optional<double> tif_elev_m, nc_elev_m, bag_elev_m;
  std::string note;
};

inline std::vector<ExpectedQuery> expected_queries() {
  std::ifstream in(chart_data("expected_queries.csv"));
  std::string line;
  std::getline(in, line);  // header
  std::vector<ExpectedQuery> out;
  auto opt = [](const std::string& s) -> std::optional<double> {
    if (s.empty()) return std::nullopt;
    return std::stod(s);
  };
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    for (int i = 0; i < 9 && std::getline(ss, cell, ','); ++i) f.push_back(cell);
    std::getline(ss, cell);
    f.resize(9);
    ExpectedQuery q;
    q.lat_deg = std::stod(f[0]);
    q.lon_deg = std::stod(f[1]);
    q.drval1_m = opt(f[2]);
    q.drval2_m = opt(f[3]);
    q.depare_count = std::stoi(f[4]);
    if (!f[5].empty()) q.natsur = std::stoi(f[5]);
    q.tif_elev_m = opt(f[6]);
    q.nc_elev_m = opt(f[7]);
    q.bag_elev_m = opt(f[8]);
    q.note = cell;
    out.push_back(q);
  }
  return out;
}

}  // namespace echotwin::test
