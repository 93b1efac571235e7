#include "server/ingest.hpp"

#include "protocol/nmea/gga.hpp"
#include "protocol/nmea/hdt.hpp"
#include "protocol/nmea/rmc.hpp"
#include "protocol/nmea/sentence.hpp"

namespace echotwin::server {

std::uint64_t IngestCounters::rejected_total() const {
  std::uint64_t n = 0;
  for (auto r : rejected) n += r;
  return n;
}

void Ingest::on_datagram(std::string_view bytes, double receive_t_s) {
  ++counters_.datagrams;
  counters_.bytes += bytes.size();
  bool any = false;
  protocol::for_each_line(bytes, [&](std::string_view line) {
    any = true;
    on_line(line, receive_t_s);
  });
  if (!any) reject(protocol::ParseError::empty);
}

void Ingest::on_line(std::string_view line, double receive_t_s) {
  using protocol::ParseError;
  auto framed = protocol::parse_sentence(line);
  if (!framed) {
    reject(framed.error());
    return;
  }
  const auto& s = *framed;
  // Each sentence updates the state only once it has parsed completely: never partly.
  if (s.formatter == "GGA" && !s.proprietary()) {
    auto g = protocol::parse_gga(s);
    if (!g) return reject(g.error());
    if (g->position) tracker_.set_position(*g->position, receive_t_s);
  } else if (s.formatter == "RMC" && !s.proprietary()) {
    auto r = protocol::parse_rmc(s);
    if (!r) return reject(r.error());
    if (r->valid && r->position) {
      tracker_.set_position(*r->position, receive_t_s);
      if (r->sog_kn) tracker_.set_sog(*r->sog_kn, receive_t_s);
      if (r->cog_deg) tracker_.set_cog(*r->cog_deg, receive_t_s);
    }
  } else if (s.formatter == "HDT" && !s.proprietary()) {
    auto h = protocol::parse_hdt(s);
    if (!h) return reject(h.error());
    if (h->heading_deg) tracker_.set_heading(*h->heading_deg, receive_t_s);
  } else {
    reject(ParseError::unknown_sentence);
    // Bounded: hostile input with ever-new formatters must not grow memory.
    constexpr std::size_t max_unknown_kinds = 64;
    std::string kind(s.proprietary() ? s.address : s.formatter);
    if (counters_.unknown.size() >= max_unknown_kinds && !counters_.unknown.count(kind)) kind = "other";
    ++counters_.unknown[kind];
    return;
  }
  ++counters_.accepted;
}

}  // namespace echotwin::server
