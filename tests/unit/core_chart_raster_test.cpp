#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/chart/chart_error.hpp"
#include "core/chart/raster_source.hpp"
#include "tests/unit/chart_fixtures.hpp"

using namespace echotwin::core;
using echotwin::test::chart_data;

namespace {
struct Grid {
  const char* label;
  std::string name;
};
std::vector<Grid> grids() {
  return {{"tif", chart_data("bathy_synth_wgs84.tif")},
          {"nc", "NETCDF:\"" + chart_data("bathy_synth_gebco_style.nc") + "\":elevation"},
          {"bag", chart_data("bathy_synth_utm29n.bag")}};
}
}  // namespace

TEST(RasterSource, ReproducesTheBilinearValuesOfExpectedQueries) {
  const auto rows = echotwin::test::expected_queries();
  for (const auto& g : grids()) {
    const RasterSource r(g.name);
    for (const auto& q : rows) {
      SCOPED_TRACE(std::string(g.label) + ": " + q.note);
      const auto want = std::string(g.label) == "tif" ? q.tif_elev_m : std::string(g.label) == "nc" ? q.nc_elev_m : q.bag_elev_m;
      const GeoPoint p{q.lat_deg, q.lon_deg};
      const auto v = r.value_at(p);
      const auto s = r.sample(p);
      if (!want) {
        EXPECT_FALSE(v);
        EXPECT_FALSE(s);  // no data, never 0 m
        continue;
      }
      ASSERT_TRUE(v);
      EXPECT_NEAR(*v, *want, 0.005 + 1e-9);  // the CSV has two decimals
      ASSERT_TRUE(s);
      EXPECT_NEAR(s->depth_below_chart_datum_m, -*want, 0.005 + 1e-9);  // elevation up -> depth down
    }
  }
}

TEST(RasterSource, DepthLiesBetweenTheFourNeighbouringCells) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> lat(49.998, 50.022), lon(-10.002, -9.978);
  for (const auto& g : grids()) {
    const RasterSource r(g.name);
    int checked = 0;
    for (int i = 0; i < 5000; ++i) {
      const GeoPoint p{lat(rng), lon(rng)};
      const auto s = r.sample(p);
      const auto n = r.neighbour_depths_m(p);
      ASSERT_EQ(bool(s), bool(n)) << g.label;
      if (!s) continue;
      ++checked;
      const auto [lo, hi] = std::minmax_element(n->begin(), n->end());
      ASSERT_GE(s->depth_below_chart_datum_m, *lo - 1e-9) << g.label;
      ASSERT_LE(s->depth_below_chart_datum_m, *hi + 1e-9) << g.label;
    }
    EXPECT_GT(checked, 3000) << g.label;
  }
}

TEST(RasterSource, SignConventionAndDatumOffset) {
  const GeoPoint p{50.004, -9.983};
  RasterOptions down;
  down.sign = GridSign::depth_down;
  down.datum_offset_m = 0.5;
  down.sediment = "fine-sand";
  const RasterSource r(chart_data("bathy_synth_wgs84.tif"), down);
  const auto s = r.sample(p);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->depth_below_chart_datum_m, -17.0 + 0.5, 0.005);
  EXPECT_EQ(s->sediment, "fine-sand");
}

TEST(RasterSource, SlopeOfTheSyntheticLinearBed) {
  // The rasters' model deepens 20 m over 0.02 deg of longitude at 50 N (README): away from the
  // shoal the gradient is 20 / (0.02 * 71 700 m) = 0.01395, about 0.80 deg, toward the east.
  const RasterSource r(chart_data("bathy_synth_wgs84.tif"));
  const auto s = r.sample({50.0165, -9.9955});
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->slope_deg, 0.80, 0.03);
  EXPECT_NEAR(s->slope_azimuth_deg, 90.0, 2.0);
}

TEST(RasterSource, LoadErrorsNameThePathAndTheReason) {
  auto reason = [](const std::string& name) {
    try {
      RasterSource r(name);
    } catch (const ChartError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos);
      return e.reason();
    }
    return std::string("loaded");
  };
  EXPECT_NE(reason(chart_data("derived/no_crs.asc")).find("no CRS"), std::string::npos);
  EXPECT_NE(reason(chart_data("README.md")).find("not a raster GDAL can read"), std::string::npos);
  EXPECT_EQ(reason(chart_data("nowhere.tif")), "no such file");
  EXPECT_NE(reason("NETCDF:\"" + chart_data("bathy_synth_gebco_style.nc") + "\":depth").find("not a raster"),
            std::string::npos);
  RasterOptions band9;
  band9.band = 9;
  try {
    RasterSource r(chart_data("bathy_synth_utm29n.bag"), band9);
    FAIL();
  } catch (const ChartError& e) {
    EXPECT_NE(e.reason().find("no band 9"), std::string::npos);
  }
}
