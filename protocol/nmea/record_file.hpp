#pragma once
// The record file (echotwin.record/1, docs/protocol.md "Record files"): every input datagram as
// received, with its receive time and source, in a line-oriented text file that a plain NMEA log
// (one sentence per line) also satisfies.
//
//   #echotwin.record/1 listen=udp://127.0.0.1:10110          (optional; any '#' line is a comment)
//   #@ t=1765627200.123456 src=udp://127.0.0.1:40000 dst=udp://127.0.0.1:10110 lines=2
//   $GPGGA,120000.00,5006.00000,N,01006.00000,W,1,10,0.9,0.0,M,50.0,M,,*hh
//   $HEHDT,274.0,T*hh
//   #@ t=1765627200.223456 src=udp://127.0.0.1:40000 lines=1 iec450
//   \s:GP0001,c:1765627200*hh\$HEHDT,274.0,T*hh
//   #@ t=1765627200.323456 src=udp://127.0.0.1:40000 hex=00ff0d0a
//   $GPHDT,274.1,T*hh                                          (a plain line: its own datagram)
//
// A "#@ " header introduces one datagram. With lines=N the datagram is the N lines that follow,
// each ended by CR LF, behind the 6-byte IEC 61162-450 header "UdPbC\0" when the header has the
// word iec450. A datagram that this form cannot give back byte for byte (bare LF, no final CR LF,
// an empty line, bytes outside 0x20..0x7e, a line starting with '#', another binary header) is
// written as hex=... of all its bytes. A line outside a header's N lines that is not blank and
// not a '#' comment is a datagram of its own: the line's text plus CR LF, with no receive time.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.hpp"

namespace echotwin::protocol {

inline constexpr std::string_view record_schema = "echotwin.record/1";

struct RecordedDatagram {
  std::optional<double> receive_t_s;  ///< receive time (s, UTC epoch); none for a plain log line
  std::string source;                 ///< "udp://IP:PORT" of the sender; empty when unknown
  std::string destination;            ///< "udp://ADDR:PORT" it was received on; empty when unknown
  std::string bytes;                  ///< the datagram exactly as received
  std::size_t line = 0;               ///< 1-based line of the file where it starts (0 when not read from a file)
  friend bool operator==(const RecordedDatagram&, const RecordedDatagram&) = default;
};

/// The file's lines for one datagram (each ended by LF). receive_t_s is written with 6 decimals
/// (microseconds); a datagram without a receive time is written as plain lines when it is in the
/// text form, else with a "#@ hex=" header and no t=.
std::string format_record(const RecordedDatagram& d);
/// The optional first line of a file: "#echotwin.record/1" plus the words given (e.g. listen=...).
std::string format_record_header(std::string_view words);

struct RecordFileError {
  std::size_t line = 0;  ///< 1-based line of the file
  std::string reason;
};

/// Every datagram of a record file or plain NMEA log, in file order. Lines end at LF (a CR before
/// it is dropped). Never throws; the first malformed header (unknown key, bad t=, bad hex, a
/// lines=N that runs past the end of the file) is the error.
core::Result<std::vector<RecordedDatagram>, RecordFileError> parse_record_file(std::string_view text);

}  // namespace echotwin::protocol
