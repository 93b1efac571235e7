#pragma once
// The echogram as an image (DESIGN §1, issue 6 item 5): the device's history drawn with the newest
// ping at the right edge and older pings scrolling to the left, one colour per level band, a depth
// scale with ticks and labels on the left, and the detected bottom as a line. Palettes: an
// FE-800-like 8- and 16-colour scale (Furuno colour sounders: weak light blue ... strong reddish
// brown, acoustics.md §2.3; the FE-800's own colour table is unverified) and the Simrad EK500 scale
// (13 stops including white, acoustics.md §2.3 from echopy's cmaps.py). PNG export via libpng.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/sounder/device.hpp"

namespace echotwin::core {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

/// colours[0] is the background (below the lowest level); the others cover [min_db, max_db] in
/// equal steps, weakest first.
struct Palette {
  std::string name;
  std::vector<Rgb> colours;
  Rgb bottom_line{255, 255, 255};
  Rgb scale_text{230, 230, 230};
  Rgb margin{0, 0, 0};
  friend bool operator==(const Palette&, const Palette&) = default;
};

Palette palette_fe800_8();
Palette palette_fe800_16();
Palette palette_ek500();
/// "fe800-8", "fe800-16" or "ek500"; nullopt for anything else.
std::optional<Palette> palette_by_name(const std::string& name);

/// The palette index for a level: 0 below min_db, then 1 .. n-1 in equal bands up to max_db.
std::size_t palette_index(double db, double min_db, double max_db, std::size_t colours);

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  ///< row-major, 3 bytes per pixel
  Image() = default;
  Image(int w, int h, Rgb fill);
  Rgb at(int x, int y) const;
  void set(int x, int y, Rgb c);  ///< ignores pixels outside the image
  friend bool operator==(const Image&, const Image&) = default;
};

struct RenderOptions {
  int width_px = 600;            ///< whole image, scale margin included
  int height_px = 400;
  int pixels_per_ping = 1;       ///< columns each ping occupies
  double min_db = -70.0;         ///< lowest level drawn (displayed Sv scale, core/echo/engine.hpp)
  double max_db = -10.0;         ///< level of the strongest colour
  Palette palette = palette_fe800_16();
  bool depth_scale = true;       ///< ticks, labels and dotted lines
  bool bottom_line = true;       ///< the detected depth, joined column to column (Bresenham)
  int scale_margin_px = 24;      ///< left margin for the scale labels
};

/// One channel's columns (oldest first) in a window of ranges: newest at the right edge.
Image render_echogram(const std::vector<const EchogramColumn*>& columns, const DisplayWindow& window,
                      const RenderOptions& options);

/// The device's echogram as the operator sees it: its display window and, in dual mode, the two
/// channels side by side (low frequency left), each panel half the width.
Image render_device(const SounderDevice& device, const RenderOptions& options);

/// A PNG (8-bit RGB, no time or text chunks, so the same image always gives the same bytes).
std::vector<std::uint8_t> encode_png(const Image& image);
/// Writes encode_png(image) to path; returns an error message, or nullopt on success.
std::optional<std::string> write_png(const Image& image, const std::string& path);
/// Decodes an 8-bit RGB PNG (for tests and tools); nullopt when it is not one.
std::optional<Image> decode_png(const std::vector<std::uint8_t>& bytes);

}  // namespace echotwin::core
