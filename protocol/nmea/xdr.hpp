#pragma once
// XDR: transducer measurements, in quadruplets; up to ten in one sentence.
//
//   $--XDR,a,x.x,a,c--c,a,x.x,a,c--c,...*hh
//          1 2   3 4    (repeat)
//   1 transducer type (A angular displacement, C temperature, P pressure, G generic, ...)
//   2 measurement   3 unit (D degrees for type A)   4 transducer name
//
// Attitude comes as type A, unit D with names ROLL, PITCH or PTCH, HEEL, TRIM (OpenCPN dashboard:
// ROLL > 0 "to starboard", PITCH/PTCH > 0 bow up). Real captures (gpsd test logs):
//   `$APXDR,A,3.861,D,ROLL*65` (pypilot.log)
//   `$IIXDR,C,,C,AIRTEMP,A,-1.0,D,HEEL,A,2.9,D,TRIM,P,,B,BARO,A,-3.9,D,RUDDER*29` (bundg_zeus_9.log)
//   `$HCXDR,A,171,D,PITCH,A,-37,D,ROLL,G,367,,MAGX,...*41` (tnt-revolution.log)
// Measurements of other types are kept (so the sentence round-trips) but carry no attitude.

#include <array>
#include <optional>
#include <string>

#include "protocol/nmea/sentence.hpp"

namespace echotwin::protocol {

struct XdrMeasurement {
  char type = 'A';
  std::optional<double> value;
  std::string unit;  ///< usually one letter; empty in real captures (`G,367,,MAGX`)
  std::string name;
  friend bool operator==(const XdrMeasurement&, const XdrMeasurement&) = default;
};

/// Which attitude angle an XDR measurement carries, if any.
enum class XdrAttitude { none, roll, pitch };

struct Xdr {
  static constexpr std::size_t max_measurements = max_fields / 4;
  std::string talker = "II";
  std::array<XdrMeasurement, max_measurements> measurements{};
  std::size_t count = 0;
  friend bool operator==(const Xdr&, const Xdr&) = default;
};

/// ROLL and HEEL are roll; PITCH, PTCH and TRIM are pitch; only for type A in degrees.
XdrAttitude xdr_attitude(const XdrMeasurement& m);

Result<Xdr> parse_xdr(const Sentence& s);
std::string format_xdr(const Xdr& x);

}  // namespace echotwin::protocol
