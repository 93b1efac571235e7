// Record files (echotwin.record/1): every datagram comes back byte for byte, a plain NMEA log is
// a valid file, and a malformed header names its line.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "protocol/nmea/datagram.hpp"
#include "protocol/nmea/record_file.hpp"
#include "protocol/nmea/sentence.hpp"

using namespace echotwin::protocol;

namespace {
std::vector<RecordedDatagram> parse_ok(const std::string& text) {
  auto r = parse_record_file(text);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().reason);
  return r.ok() ? r.value() : std::vector<RecordedDatagram>{};
}
RecordFileError parse_error(const std::string& text) {
  auto r = parse_record_file(text);
  EXPECT_FALSE(r.ok());
  return r.ok() ? RecordFileError{} : r.error();
}
}  // namespace

TEST(RecordFile, TextDatagramIsWrittenAsItsLines) {
  const auto hdt = frame_sentence("GPHDT,274.0,T"), rot = frame_sentence("HEROT,0.0,A");
  RecordedDatagram d{1765627200.123456, "udp://127.0.0.1:40000", "udp://127.0.0.1:10110", hdt + rot, 0};
  const auto text = format_record(d);
  EXPECT_EQ(text, "#@ t=1765627200.123456 src=udp://127.0.0.1:40000 dst=udp://127.0.0.1:10110 lines=2\n" +
                      hdt.substr(0, hdt.size() - 2) + "\n" + rot.substr(0, rot.size() - 2) + "\n");
  auto back = parse_ok(format_record_header("listen=udp://127.0.0.1:10110") + text);
  ASSERT_EQ(back.size(), 1u);
  d.line = 2;
  EXPECT_EQ(back[0], d);
}

TEST(RecordFile, Iec450DatagramKeepsItsHeaderReadable) {
  const auto dg = format_iec450("GP0001", 7, 1765627200.0, frame_sentence("GPHDT,274.0,T"));
  RecordedDatagram d{12.5, "udp://10.0.0.9:5000", "", dg, 0};
  const auto text = format_record(d);
  EXPECT_NE(text.find(" lines=1 iec450\n\\s:GP0001"), std::string::npos) << text;
  EXPECT_EQ(text.find('\0'), std::string::npos);
  auto back = parse_ok(text);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].bytes, dg);
  EXPECT_EQ(back[0].receive_t_s, 12.5);
}

TEST(RecordFile, DatagramsTheTextFormCannotCarryGoToHex) {
  for (const std::string& bytes : {std::string("$GPHDT,274.0,T*03\n"),            // bare LF
                                  std::string("$GPHDT,274.0,T*03"),              // no terminator
                                  std::string("\r\n"),                           // an empty line
                                  std::string("#@ t=1 lines=1\r\n"),             // looks like a header
                                  std::string("a\0b\xff\r\n", 6),                // binary
                                  std::string("")}) {                            // empty datagram
    RecordedDatagram d{3.0, "udp://[::1]:9", "", bytes, 0};
    const auto text = format_record(d);
    EXPECT_NE(text.find(" hex="), std::string::npos) << text;
    auto back = parse_ok(text);
    ASSERT_EQ(back.size(), 1u) << text;
    EXPECT_EQ(back[0].bytes, bytes);
    EXPECT_EQ(back[0].source, "udp://[::1]:9");
  }
}

TEST(RecordFile, PlainNmeaLogIsAValidFile) {
  const std::string log = "$GPGGA,120000.00,5006.00000,N,01006.00000,W,1,10,0.9,0.0,M,50.0,M,,*4C\r\n"
                          "# a comment\n"
                          "\n"
                          "$HEHDT,274.0,T*2A\n"
                          "\\s:GP0001,c:1765627200*5B\\$GPHDT,1.0,T*3B";
  auto back = parse_ok(log);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[0].bytes, "$GPGGA,120000.00,5006.00000,N,01006.00000,W,1,10,0.9,0.0,M,50.0,M,,*4C\r\n");
  EXPECT_FALSE(back[0].receive_t_s);
  EXPECT_EQ(back[1].bytes, "$HEHDT,274.0,T*2A\r\n");
  EXPECT_EQ(back[1].line, 4u);
  EXPECT_EQ(back[2].bytes, "\\s:GP0001,c:1765627200*5B\\$GPHDT,1.0,T*3B\r\n");
  // Written back, an untimed one-line datagram is a plain line again.
  EXPECT_EQ(format_record(back[1]), "$HEHDT,274.0,T*2A\n");
}

TEST(RecordFile, RandomDatagramsComeBackByteForByte) {
  std::mt19937 rng(20261213);
  std::vector<RecordedDatagram> all;
  std::string file = format_record_header("");
  std::size_t line = 1;
  for (int i = 0; i < 2000; ++i) {
    RecordedDatagram d;
    d.receive_t_s = 1.7e9 + i * 0.25;
    d.source = "udp://127.0.0.1:" + std::to_string(1000 + i % 7);
    const int kind = static_cast<int>(rng() % 4);
    if (kind == 0) {
      d.bytes = frame_sentence("GPHDT," + std::to_string(rng() % 360) + ".0,T");
    } else if (kind == 1) {
      d.bytes = format_iec450("GP0001", i % 999 + 1, d.receive_t_s, frame_sentence("GPHDT,1.0,T")) +
                frame_sentence("GPROT,0.0,A");
    } else {
      const std::size_t n = rng() % 120;
      for (std::size_t k = 0; k < n; ++k)
        d.bytes.push_back(kind == 2 ? static_cast<char>(rng()) : "$GP,*\r\n\\:"[rng() % 10]);
    }
    const auto text = format_record(d);
    d.line = line + 1;
    for (char c : text) line += c == '\n';
    file += text;
    all.push_back(d);
  }
  const auto back = parse_ok(file);
  ASSERT_EQ(back.size(), all.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(back[i].bytes, all[i].bytes) << i;
    EXPECT_NEAR(*back[i].receive_t_s, *all[i].receive_t_s, 1e-6) << i;
    EXPECT_EQ(back[i].source, all[i].source) << i;
    EXPECT_EQ(back[i].line, all[i].line) << i;
  }
}

TEST(RecordFile, MalformedHeadersNameTheirLine) {
  EXPECT_EQ(parse_error("$GPHDT,1.0,T*3B\n#@ t=abc lines=1\nx\n").line, 2u);
  EXPECT_NE(parse_error("#@ t=abc lines=1\nx\n").reason.find("t='abc'"), std::string::npos);
  EXPECT_NE(parse_error("#@ t=1 lines=3\n$A\n").reason.find("file ends"), std::string::npos);
  // A count near SIZE_MAX must not wrap the end-of-file check (found by record_file_fuzz).
  EXPECT_NE(parse_error("#@ t=2 lines=18446744073709551615\n$GPHDT,2.0,T*38\n").reason.find("file ends"),
            std::string::npos);
  EXPECT_NE(parse_error("#@ t=1 hex=0g\n").reason.find("hex"), std::string::npos);
  EXPECT_NE(parse_error("#@ t=1 hex=abc\n").reason.find("odd"), std::string::npos);
  EXPECT_NE(parse_error("#@ t=1 colour=red lines=1\nx\n").reason.find("colour"), std::string::npos);
  EXPECT_NE(parse_error("#@ t=1\n").reason.find("exactly one"), std::string::npos);
  EXPECT_NE(parse_error("#@ t=1 lines=1 hex=00\nx\n").reason.find("exactly one"), std::string::npos);
  EXPECT_NE(parse_error("#@ t=1 lines=0\n").reason.find("lines='0'"), std::string::npos);
  EXPECT_EQ(parse_error("\n\n#@ lines=1 bogus\nx\n").line, 3u);
}
