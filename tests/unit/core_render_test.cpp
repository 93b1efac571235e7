#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/render/echogram.hpp"

using namespace echotwin::core;

namespace {

/// A column over [0, range) with -100 dB everywhere except `level` from band_top_m to band_top_m + 2 m.
EchogramColumn column(double t_s, double band_top_m, float level, std::optional<double> detected, double range_m = 50.0,
                      std::size_t n = 500) {
  EchogramColumn c;
  c.t_s = t_s;
  c.frequency_hz = 50000.0;
  c.range_start_m = 0.0;
  c.range_step_m = range_m / static_cast<double>(n);
  c.centi_db.assign(n, to_centi_db(-100.0f));
  for (std::size_t i = 0; i < n; ++i) {
    const double r = i * c.range_step_m;
    if (r >= band_top_m && r < band_top_m + 2.0) c.centi_db[i] = to_centi_db(level);
  }
  c.detected_depth_below_transducer_m = detected;
  return c;
}

RenderOptions plain(int w, int h) {
  RenderOptions o;
  o.width_px = w;
  o.height_px = h;
  o.depth_scale = false;
  o.bottom_line = false;
  return o;
}

}  // namespace

TEST(RenderPalette, SizesAndEnds) {
  EXPECT_EQ(palette_fe800_8().colours.size(), 8u);
  EXPECT_EQ(palette_fe800_16().colours.size(), 16u);
  const Palette ek = palette_ek500();
  ASSERT_EQ(ek.colours.size(), 13u);
  EXPECT_EQ(ek.colours.front(), (Rgb{255, 255, 255}));   // echopy EK500: white first
  EXPECT_EQ(ek.colours.back(), (Rgb{120, 60, 40}));      // dark brown (.4705, .2353, .1568)
  EXPECT_EQ(palette_fe800_8().colours.back(), palette_fe800_16().colours.back());  // same strongest colour
  EXPECT_TRUE(palette_by_name("ek500"));
  EXPECT_FALSE(palette_by_name("rainbow"));
}

TEST(RenderPalette, IndexIsMonotonicAndBounded) {
  EXPECT_EQ(palette_index(-71.0, -70.0, -10.0, 16), 0u);
  EXPECT_EQ(palette_index(std::nan(""), -70.0, -10.0, 16), 0u);
  EXPECT_EQ(palette_index(-70.0, -70.0, -10.0, 16), 1u);
  EXPECT_EQ(palette_index(-10.0, -70.0, -10.0, 16), 15u);
  EXPECT_EQ(palette_index(1e300, -70.0, -10.0, 16), 15u);
  std::size_t prev = 0;
  for (double db = -80.0; db <= 0.0; db += 0.25) {
    const std::size_t k = palette_index(db, -70.0, -10.0, 16);
    EXPECT_GE(k, prev);
    EXPECT_LT(k, 16u);
    prev = k;
  }
  // 15 colours over 60 dB: 4 dB each.
  EXPECT_EQ(palette_index(-70.0 + 4.0 * 3 + 0.01, -70.0, -10.0, 16), 4u);
}

TEST(RenderEchogram, NewestAtTheRightOlderScrollLeftAtTheirDepth) {
  std::vector<EchogramColumn> cols;
  cols.push_back(column(0.0, 10.0, -12.0f, 10.0));   // oldest: band at 10 m
  cols.push_back(column(1.0, 30.0, -12.0f, 30.0));   // newest: band at 30 m
  std::vector<const EchogramColumn*> ptrs{&cols[0], &cols[1]};
  const RenderOptions o = plain(100, 100);
  const Image img = render_echogram(ptrs, {0.0, 50.0, false, 0.0}, o);
  const Rgb strong = o.palette.colours[palette_index(-12.0, o.min_db, o.max_db, o.palette.colours.size())];
  const Rgb bg = o.palette.colours[0];
  // Newest column at x = 99: band rows 60..63 (30 m .. 32 m of 50 m on 100 rows).
  EXPECT_EQ(img.at(99, 61), strong);
  EXPECT_EQ(img.at(99, 21), bg);
  EXPECT_EQ(img.at(99, 59), bg);
  // The older one at x = 98, band at rows 20..23.
  EXPECT_EQ(img.at(98, 21), strong);
  EXPECT_EQ(img.at(98, 61), bg);
  // Before the history began: background.
  EXPECT_EQ(img.at(10, 21), bg);

  // One more ping scrolls everything one column to the left.
  cols.push_back(column(2.0, 40.0, -12.0f, 40.0));
  std::vector<const EchogramColumn*> ptrs3{&cols[0], &cols[1], &cols[2]};
  const Image next = render_echogram(ptrs3, {0.0, 50.0, false, 0.0}, o);
  for (int x = 0; x < 99; ++x)
    for (int y = 0; y < 100; ++y) ASSERT_EQ(next.at(x, y), img.at(x + 1, y)) << x << "," << y;
  EXPECT_EQ(next.at(99, 81), strong);
}

TEST(RenderEchogram, ShiftedAndZoomedWindowsMapRangeToRows) {
  EchogramColumn c = column(0.0, 30.0, -12.0f, 30.0);
  const RenderOptions o = plain(10, 100);
  const Rgb strong = o.palette.colours[palette_index(-12.0, o.min_db, o.max_db, o.palette.colours.size())];
  // Window 25..35 m: 30 m is at row 50, the 2 m band fills rows 50..69.
  const Image z = render_echogram({&c}, {25.0, 35.0, false, 0.0}, o);
  EXPECT_NE(z.at(9, 49), strong);
  EXPECT_EQ(z.at(9, 50), strong);
  EXPECT_EQ(z.at(9, 69), strong);
  EXPECT_NE(z.at(9, 70), strong);
}

TEST(RenderEchogram, BottomLineAndBottomLock) {
  std::vector<EchogramColumn> cols{column(0, 20.0, -12.0f, 20.0), column(1, 25.0, -12.0f, 25.0), column(2, 0, -200.0f, std::nullopt),
                                   column(3, 30.0, -12.0f, 30.0)};
  std::vector<const EchogramColumn*> ptrs;
  for (auto& c : cols) ptrs.push_back(&c);
  RenderOptions o = plain(50, 100);
  o.bottom_line = true;
  const Image img = render_echogram(ptrs, {0.0, 50.0, false, 0.0}, o);
  EXPECT_EQ(img.at(49, 60), o.palette.bottom_line);  // newest, 30 m
  EXPECT_EQ(img.at(46, 40), o.palette.bottom_line);  // oldest, 20 m
  EXPECT_EQ(img.at(47, 50), o.palette.bottom_line);  // 25 m
  // Bottom lock: every column's bottom at the locked line (row 80 of a 10 m window, bottom at 8 m).
  o.bottom_line = false;
  const Image locked = render_echogram(ptrs, {22.0, 32.0, true, 30.0}, o);
  const Rgb strong = o.palette.colours[palette_index(-12.0, o.min_db, o.max_db, o.palette.colours.size())];
  for (int x : {46, 47, 49}) {
    EXPECT_EQ(locked.at(x, 80), strong) << x;
    EXPECT_NE(locked.at(x, 78), strong) << x;
  }
  EXPECT_EQ(locked.at(48, 80), o.palette.colours[0]);  // no bottom: nothing to lock on
}

TEST(RenderEchogram, DepthScaleDrawsTicksInTheMargin) {
  EchogramColumn c = column(0.0, 30.0, -12.0f, 30.0);
  RenderOptions o = plain(60, 100);
  o.depth_scale = true;
  const Image img = render_echogram({&c}, {0.0, 50.0, false, 0.0}, o);
  // 1-2-5 step over 50 m: 10 m ticks at rows 0, 20, 40, 60, 80 (and 99 for 50 m) at the margin edge.
  for (int y : {20, 40, 60, 80}) EXPECT_EQ(img.at(o.scale_margin_px - 1, y), o.palette.scale_text) << y;
  EXPECT_EQ(img.at(o.scale_margin_px - 1, 30), o.palette.margin);
}

TEST(RenderPng, RoundTripAndSameBytes) {
  Image img(17, 9, {1, 2, 3});
  img.set(3, 4, {250, 10, 200});
  const auto a = encode_png(img), b = encode_png(img);
  ASSERT_GT(a.size(), 8u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a[1], 'P');
  const auto back = decode_png(a);
  ASSERT_TRUE(back);
  EXPECT_EQ(*back, img);
  EXPECT_FALSE(decode_png({1, 2, 3}));
  EXPECT_TRUE(encode_png(Image()).empty());
  const auto path = (std::filesystem::temp_directory_path() / "echotwin_render_test.png").string();
  ASSERT_FALSE(write_png(img, path));
  std::ifstream f(path, std::ios::binary);
  std::vector<std::uint8_t> disk((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_EQ(disk, a);
  std::remove(path.c_str());
  EXPECT_TRUE(write_png(img, "/nonexistent-dir/x.png"));
}

TEST(RenderDevice, DualChannelsSideBySide) {
  Scene scene = embedded_default_scene();
  scene.device.frequency_mode = FrequencyMode::dual;
  scene.device.samples_per_ping = 100;
  SounderDevice dev(scene);
  const auto ch = dev.channels();
  ASSERT_EQ(ch.size(), 2u);
  for (const auto& c : ch) {
    Ping p;
    p.settings = c;
    p.range_step_m = c.range_m / 100.0;
    // Low channel strong everywhere, high channel empty.
    p.samples_db.assign(100, c.frequency_hz < 100000.0 ? -12.0f : -100.0f);
    dev.on_ping(p, std::nullopt);
  }
  RenderOptions o = plain(202, 50);
  const Image img = render_device(dev, o);
  EXPECT_EQ(img.width, 202);
  const Rgb strong = o.palette.colours[palette_index(-12.0, o.min_db, o.max_db, o.palette.colours.size())];
  EXPECT_EQ(img.at(99, 25), strong);                // right edge of the left (50 kHz) panel
  EXPECT_EQ(img.at(201, 25), o.palette.colours[0]);  // right edge of the right (200 kHz) panel
}
