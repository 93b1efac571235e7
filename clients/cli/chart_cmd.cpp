// echotwin chart depth | info: query chart sources at points, and list what a chart file holds
// (DESIGN §5.6). Depths are below chart datum; "no data" prints null, never 0.

#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "clients/cli/command.hpp"
#include "core/chart/chart_error.hpp"
#include "core/chart/chart_info.hpp"
#include "core/chart/chart_stack.hpp"
#include "core/scene/scene.hpp"

namespace echotwin::cli {

namespace {

struct DepthArgs {
  std::vector<std::string> charts;
  std::string scene_path;
  std::vector<std::string> at;
};

bool parse_lat_lon(const std::string& s, core::GeoPoint& out) {
  std::istringstream in(s);
  char comma = 0;
  double lat = 0, lon = 0;
  if (!(in >> lat >> comma >> lon) || comma != ',') return false;
  in >> std::ws;
  if (!in.eof() || lat < -90 || lat > 90 || lon < -180 || lon > 180) return false;
  out = {lat, lon};
  return true;
}

nlohmann::json sample_json(core::GeoPoint p, const std::optional<core::ChartSample>& s) {
  nlohmann::json j;
  j["lat_deg"] = p.lat_deg;
  j["lon_deg"] = p.lon_deg;
  if (!s) {
    j["depth_m"] = nullptr;
    j["band_m"] = nullptr;
    j["sediment"] = nullptr;
    j["slope_deg"] = nullptr;
    j["source"] = nullptr;
    return j;
  }
  j["depth_m"] = s->depth_below_chart_datum_m;
  if (s->band) {
    j["band_m"] = {s->band->drval1_m, s->band->drval2_m ? nlohmann::json(*s->band->drval2_m) : nlohmann::json(nullptr)};
  } else {
    j["band_m"] = nullptr;
  }
  j["sediment"] = s->sediment.empty() ? nlohmann::json(nullptr) : nlohmann::json(s->sediment);
  j["slope_deg"] = s->slope_deg;
  j["source"] = s->source;
  return j;
}

int run_depth(const DepthArgs& a) {
  std::vector<core::GeoPoint> points;
  for (const auto& s : a.at) {
    core::GeoPoint p;
    if (!parse_lat_lon(s, p)) {
      std::cerr << "echotwin chart depth: --at expects LAT,LON in degrees, got '" << s << "'\n";
      return 2;
    }
    points.push_back(p);
  }
  core::ChartStack stack;
  try {
    if (!a.scene_path.empty()) {
      stack = core::make_chart_stack(core::load_scene_file(a.scene_path));
    } else {
      for (const auto& c : a.charts) stack.add(core::open_chart_source(c));
    }
  } catch (const std::exception& e) {
    std::cerr << "echotwin chart depth: " << e.what() << "\n";
    return 2;
  }
  for (const auto& p : points) std::cout << sample_json(p, stack.sample(p)).dump() << "\n";
  return 0;
}

int run_info(const std::string& path) {
  try {
    std::cout << core::describe_chart_file(path).dump(2) << "\n";
  } catch (const core::ChartError& e) {
    std::cerr << "echotwin chart info: " << e.what() << "\n";
    return 2;
  }
  return 0;
}

const RegisterCommand reg([](CLI::App& root) {
  auto* chart = root.add_subcommand("chart", "Chart depth and seabed: query sources, describe files");
  chart->require_subcommand(1);

  auto args = std::make_shared<DepthArgs>();
  auto* depth = chart->add_subcommand("depth", "Depth below chart datum, band, sediment and slope at points, as JSON lines");
  auto* charts = depth->add_option("--chart", args->charts,
                                   "A chart source: builtin, an S-57 cell (.000), or a GDAL raster (NETCDF:\"f.nc\":var); "
                                   "repeat for a stack, first wins");
  depth->add_option("--scene", args->scene_path, "Use the chart sources of this scene file instead")
      ->check(CLI::ExistingFile)
      ->excludes(charts);
  depth->add_option("--at", args->at, "A point LAT,LON in degrees; repeatable")->required();
  depth->callback([args] {
    if (args->charts.empty() && args->scene_path.empty()) {
      std::cerr << "echotwin chart depth: give --chart PATH|builtin or --scene FILE\n";
      throw ExitStatus{2};
    }
    const int rc = run_depth(*args);
    if (rc != 0) throw ExitStatus{rc};
  });

  auto path = std::make_shared<std::string>();
  auto* info = chart->add_subcommand("info", "What a chart file holds and which parts echotwin uses, as JSON");
  info->add_option("path", *path, "Chart file (S-57 cell or GDAL raster name)")->required();
  info->callback([path] {
    const int rc = run_info(*path);
    if (rc != 0) throw ExitStatus{rc};
  });
});

}  // namespace

}  // namespace echotwin::cli
