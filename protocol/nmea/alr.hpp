#pragma once
// ALR: set alarm state (IEC 61162-1; "Alert I/F 1" of the FE-800).
//
//   $--ALR,hhmmss.ss,xxx,A,A,c--c*hh
//          1         2   3 4 5
//   1 time of the alarm condition change (UTC)   2 local alarm number (000-999)
//   3 condition: A threshold exceeded / V not exceeded   4 acknowledge state: A acknowledged /
//   V unacknowledged   5 alarm text   (FE-800 manual p. AP-3; JRC JFE-400 manual)

#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct Alr {
  std::string talker = "SD";
  std::optional<double> utc_time_of_day_s;
  int alarm_id = 0;
  bool active = false;        ///< condition A
  bool acknowledged = false;  ///< acknowledge state A
  std::string text;
  friend bool operator==(const Alr&, const Alr&) = default;
};

Result<Alr> parse_alr(const Sentence& s);
/// The text is cut to keep the sentence within 82 characters; '*', ',', '$', '!', '\' and
/// non-printable characters in it are replaced by spaces (they are reserved in IEC 61162-1).
std::string format_alr(const Alr& a);

}  // namespace echotwin::protocol
