#pragma once
// Field readers and writers shared by the sentence files. An empty field is "absent"
// (std::nullopt), never 0; a non-empty field that is not a valid value is an error.

#include <optional>
#include <string>
#include <string_view>

#include "core/units.hpp"
#include "protocol/nmea/parse_error.hpp"

namespace echotwin::protocol::fields {

/// A decimal number; empty gives nullopt; anything else that is not a finite number is an error.
Result<std::optional<double>> number(std::string_view f);
/// A non-negative integer; empty gives nullopt.
Result<std::optional<int>> integer(std::string_view f);
/// A single character field; empty gives nullopt.
Result<std::optional<char>> character(std::string_view f);

/// Status letter: 'A' valid gives true, 'V' void gives false, empty gives nullopt.
Result<std::optional<bool>> status_av(std::string_view f);
/// A magnitude with a hemisphere letter (e.g. variation "3.1","W"): `neg` makes it negative.
/// Both empty gives nullopt; a value without a letter (or the reverse) is an error.
Result<std::optional<double>> signed_by_letter(std::string_view value, std::string_view letter, char pos, char neg);
/// Checks a unit or marker field: empty or exactly `expected`.
bool marker_ok(std::string_view f, std::string_view expected);

/// hhmmss[.ss] as seconds of the UTC day; empty gives nullopt.
Result<std::optional<double>> time_of_day_s(std::string_view f);

/// A position sentence's time field: a damaged time is not an error of the whole sentence. Bridge
/// Command 5.10.1 writes ".00" for the time of RMC and GGA (fixed in 5.10.3); the position beside
/// it is sound, so the caller keeps it and marks the time unusable.
struct PositionTime {
  std::optional<double> time_of_day_s;  ///< empty field or damaged: nullopt
  bool damaged = false;                 ///< not empty and not a valid hhmmss[.ss]
};
PositionTime position_time(std::string_view f);

/// Latitude ddmm.mm + N/S and longitude dddmm.mm + E/W; both empty gives nullopt.
Result<std::optional<core::GeoPoint>> position(std::string_view lat, std::string_view ns,
                                               std::string_view lon, std::string_view ew);

/// Fixed-point text with `decimals` digits after the point.
std::string fixed(double x, int decimals);
/// Fixed-point text, or an empty field when absent.
std::string fixed(const std::optional<double>& x, int decimals);
/// Seconds of the UTC day as hhmmss.ss.
std::string time_of_day(double seconds_of_day);
/// Latitude as "ddmm.mmmmm,N" and longitude as "dddmm.mmmmm,E" (5 decimals of a minute, ~2 cm).
std::string latitude(double lat_deg);
std::string longitude(double lon_deg);

}  // namespace echotwin::protocol::fields
