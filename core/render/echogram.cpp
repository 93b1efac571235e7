#include "core/render/echogram.hpp"

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <fstream>

#include <png.h>

#include "core/echo/l0_image.hpp"  // bresenham_line

namespace echotwin::core {

namespace {

Palette from_stops(std::string name, Rgb background, const std::vector<Rgb>& stops, std::size_t n) {
  Palette p;
  p.name = std::move(name);
  p.colours.push_back(background);
  if (n <= stops.size()) {
    p.colours.insert(p.colours.end(), stops.begin(), stops.begin() + static_cast<long>(n));
    return p;
  }
  // Linear interpolation between the stops, n colours from the first stop to the last.
  for (std::size_t i = 0; i < n; ++i) {
    const double x = static_cast<double>(i) * static_cast<double>(stops.size() - 1) / static_cast<double>(n - 1);
    const std::size_t k = std::min(static_cast<std::size_t>(x), stops.size() - 2);
    const double f = x - static_cast<double>(k);
    const auto mix = [&](std::uint8_t a, std::uint8_t b) {
      return static_cast<std::uint8_t>(std::lround(a + f * (static_cast<double>(b) - a)));
    };
    p.colours.push_back({mix(stops[k].r, stops[k + 1].r), mix(stops[k].g, stops[k + 1].g), mix(stops[k].b, stops[k + 1].b)});
  }
  return p;
}

// Furuno colour sounders (acoustics.md §2.3): weak light blue, then blue, green, yellow, orange,
// red, strongest reddish brown, on a dark blue ground. The RGB values are ours.
const std::vector<Rgb> furuno_stops{{110, 190, 255}, {20, 90, 240}, {0, 190, 90}, {250, 235, 0},
                                    {255, 150, 0},   {240, 30, 0},  {150, 40, 20}};
constexpr Rgb furuno_background{0, 0, 70};

// 3x5 glyphs for the scale labels: digits, then 'm'. Each row is 3 bits, MSB left.
constexpr std::uint8_t glyphs[11][5] = {
    {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1}, {7, 4, 7, 1, 7},
    {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7}, {0, 0, 7, 7, 5}};

void draw_text(Image& img, int x, int y, const std::string& s, Rgb c) {
  for (char ch : s) {
    const int g = ch >= '0' && ch <= '9' ? ch - '0' : ch == 'm' ? 10 : -1;
    if (g >= 0)
      for (int row = 0; row < 5; ++row)
        for (int col = 0; col < 3; ++col)
          if (glyphs[g][row] & (4 >> col)) img.set(x + col, y + row, c);
    x += 4;
  }
}

/// A tick step of 1, 2 or 5 times a power of ten giving about `ticks` ticks over span.
double nice_step(double span, int ticks) {
  const double raw = span / std::max(ticks, 1);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10.0 * p;
}

std::string label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f", std::max(v, 0.0));
  return buf;
}

}  // namespace

Palette palette_fe800_8() { return from_stops("fe800-8", furuno_background, furuno_stops, 7); }
Palette palette_fe800_16() { return from_stops("fe800-16", furuno_background, furuno_stops, 15); }

Palette palette_ek500() {
  // echopy/plotting/cmaps.py EK500 (acoustics.md §2.3): white is the background, then 12 colours.
  const auto c = [](double r, double g, double b) {
    return Rgb{static_cast<std::uint8_t>(std::lround(r * 255)), static_cast<std::uint8_t>(std::lround(g * 255)),
               static_cast<std::uint8_t>(std::lround(b * 255))};
  };
  Palette p;
  p.name = "ek500";
  p.colours = {c(1, 1, 1),         c(.6235, .6235, .6235), c(.3725, .3725, .3725), c(0, 0, 1),
               c(0, 0, .5),        c(0, .749, 0),          c(0, .5, 0),            c(1, 1, 0),
               c(1, .5, 0),        c(1, 0, .749),          c(1, 0, 0),             c(.6509, .3255, .2353),
               c(.4705, .2353, .1568)};
  p.bottom_line = {0, 0, 0};
  p.scale_text = {20, 20, 20};
  p.margin = {255, 255, 255};
  return p;
}

std::optional<Palette> palette_by_name(const std::string& name) {
  if (name == "fe800-8") return palette_fe800_8();
  if (name == "fe800-16") return palette_fe800_16();
  if (name == "ek500") return palette_ek500();
  return std::nullopt;
}

std::size_t palette_index(double db, double min_db, double max_db, std::size_t colours) {
  if (colours < 2 || !(db >= min_db)) return 0;  // NaN and weak: background
  const double span = max_db > min_db ? max_db - min_db : 1.0;
  const double x = (db - min_db) / span * static_cast<double>(colours - 1);
  return std::min<std::size_t>(1 + static_cast<std::size_t>(std::min(x, 1.0e6)), colours - 1);
}

Image::Image(int w, int h, Rgb fill) : width(std::max(w, 0)), height(std::max(h, 0)) {
  rgb.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  for (std::size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = fill.r;
    rgb[i + 1] = fill.g;
    rgb[i + 2] = fill.b;
  }
}

Rgb Image::at(int x, int y) const {
  const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
  return {rgb.at(i), rgb.at(i + 1), rgb.at(i + 2)};
}

void Image::set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
  rgb[i] = c.r;
  rgb[i + 1] = c.g;
  rgb[i + 2] = c.b;
}

Image render_echogram(const std::vector<const EchogramColumn*>& columns, const DisplayWindow& window,
                      const RenderOptions& o) {
  const Palette& pal = o.palette;
  Image img(o.width_px, o.height_px, pal.margin);
  const int margin = o.depth_scale ? std::clamp(o.scale_margin_px, 0, o.width_px) : 0;
  const int plot_w = o.width_px - margin;
  const int h = o.height_px;
  if (plot_w <= 0 || h <= 0 || pal.colours.empty()) return img;
  const double top = window.top_m;
  const double span = window.bottom_m > window.top_m ? window.bottom_m - window.top_m : 1.0;
  const int ppp = std::max(o.pixels_per_ping, 1);
  const auto row_of = [&](double r_m) { return static_cast<int>(std::floor((r_m - top) / span * h)); };

  // Columns: the newest at the right edge, older ones to the left until the plot is full.
  const std::size_t slots = static_cast<std::size_t>((plot_w + ppp - 1) / ppp);
  const std::size_t shown = std::min(columns.size(), slots);
  std::vector<Rgb> strip(static_cast<std::size_t>(h));
  for (std::size_t i = 0; i < slots; ++i) {
    const int x1 = margin + plot_w - static_cast<int>(i) * ppp;  // exclusive
    if (i >= shown) {
      for (int x = std::max(x1 - ppp, margin); x < x1; ++x)
        for (int y = 0; y < h; ++y) img.set(x, y, pal.colours[0]);
      continue;
    }
    const EchogramColumn& c = *columns[columns.size() - 1 - i];
    const bool skip = window.bottom_locked && !c.detected_depth_below_transducer_m;
    const double lock = window.bottom_locked && c.detected_depth_below_transducer_m
                            ? *c.detected_depth_below_transducer_m - window.locked_bottom_m
                            : 0.0;
    for (int y = 0; y < h; ++y) {
      const double r = top + (y + 0.5) / h * span + lock;
      const auto db = skip ? std::nullopt : c.db_at_range(r);
      strip[static_cast<std::size_t>(y)] =
          pal.colours[db ? palette_index(*db, o.min_db, o.max_db, pal.colours.size()) : 0];
    }
    for (int x = std::max(x1 - ppp, margin); x < x1; ++x)
      for (int y = 0; y < h; ++y) img.set(x, y, strip[static_cast<std::size_t>(y)]);
  }

  if (o.bottom_line) {
    // The detected bottom, joined from column to column with Bresenham (gaps where it was lost).
    std::optional<std::pair<int, int>> prev;
    for (std::size_t i = 0; i < shown; ++i) {
      const EchogramColumn& c = *columns[columns.size() - 1 - i];
      if (!c.detected_depth_below_transducer_m) {
        prev.reset();
        continue;
      }
      const double d = window.bottom_locked ? window.locked_bottom_m : *c.detected_depth_below_transducer_m;
      const int x = margin + plot_w - static_cast<int>(i) * ppp - (ppp + 1) / 2;
      const int y = row_of(d);
      if (prev) {
        bresenham_line(prev->first, prev->second, x, y, [&](int px, int py) {
          if (px >= margin) img.set(px, py, pal.bottom_line);
        });
      } else if (x >= margin) {
        img.set(x, y, pal.bottom_line);
      }
      prev = std::make_pair(x, y);
    }
  }

  if (o.depth_scale) {
    // Ticks at a 1-2-5 step, a dotted line across the plot, and the depth in the margin.
    const double step = nice_step(span, 5);
    for (double v = std::ceil(top / step) * step; v <= window.bottom_m + 1e-9; v += step) {
      const int y = std::clamp(row_of(v), 0, h - 1);
      for (int x = margin - 3; x < margin; ++x) img.set(x, y, pal.scale_text);
      for (int x = margin; x < o.width_px; x += 4)
        if (img.at(x, y) == pal.colours[0]) img.set(x, y, pal.scale_text);
      draw_text(img, 1, std::clamp(y - 2, 0, std::max(h - 5, 0)), label(v), pal.scale_text);
    }
    draw_text(img, 1, std::max(h - 6, 0), "m", pal.scale_text);
  }
  return img;
}

Image render_device(const SounderDevice& device, const RenderOptions& options) {
  const auto channels = device.channels();
  const DisplayWindow window = device.display_window();
  if (channels.size() < 2) return render_echogram(device.history().channel(channels.front().frequency_hz), window, options);
  // Dual: two panels side by side with a 2-pixel divider.
  constexpr int divider = 2;
  RenderOptions half = options;
  half.width_px = std::max((options.width_px - divider) / 2, 1);
  Image out(options.width_px, options.height_px, options.palette.margin);
  for (std::size_t k = 0; k < 2; ++k) {
    const Image panel = render_echogram(device.history().channel(channels[k].frequency_hz), window, half);
    const int x0 = k == 0 ? 0 : options.width_px - half.width_px;
    for (int y = 0; y < panel.height; ++y)
      for (int x = 0; x < panel.width; ++x) out.set(x0 + x, y, panel.at(x, y));
  }
  return out;
}

namespace {
void png_to_vector(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}
void png_flush_nothing(png_structp) {}

struct ReadBuffer {
  const std::vector<std::uint8_t>* bytes;
  std::size_t pos;
};
void png_from_vector(png_structp png, png_bytep data, png_size_t length) {
  auto* in = static_cast<ReadBuffer*>(png_get_io_ptr(png));
  if (in->pos + length > in->bytes->size()) png_error(png, "truncated");
  std::copy_n(in->bytes->data() + in->pos, length, data);
  in->pos += length;
}
}  // namespace

std::vector<std::uint8_t> encode_png(const Image& image) {
  std::vector<std::uint8_t> out;
  if (image.width <= 0 || image.height <= 0) return out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return out;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return out;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return {};
  }
  png_set_write_fn(png, &out, png_to_vector, png_flush_nothing);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 6);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y)
    png_write_row(png, image.rgb.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(image.width) * 3);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

std::optional<std::string> write_png(const Image& image, const std::string& path) {
  const auto bytes = encode_png(image);
  if (bytes.empty()) return "cannot encode an empty image";
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return "cannot open '" + path + "' for writing";
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) return "cannot write '" + path + "'";
  return std::nullopt;
}

std::optional<Image> decode_png(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0) return std::nullopt;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return std::nullopt;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return std::nullopt;
  }
  Image img;
  ReadBuffer in{&bytes, 0};
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return std::nullopt;
  }
  png_set_read_fn(png, &in, png_from_vector);
  png_read_info(png, info);
  if (png_get_color_type(png, info) != PNG_COLOR_TYPE_RGB || png_get_bit_depth(png, info) != 8) {
    png_destroy_read_struct(&png, &info, nullptr);
    return std::nullopt;
  }
  const int w = static_cast<int>(png_get_image_width(png, info)), h = static_cast<int>(png_get_image_height(png, info));
  img = Image(w, h, {});
  for (int y = 0; y < h; ++y) png_read_row(png, img.rgb.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w) * 3, nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return img;
}

}  // namespace echotwin::core
