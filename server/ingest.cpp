#include "server/ingest.hpp"

#include <cmath>
#include <optional>

#include <spdlog/spdlog.h>

#include "protocol/nmea/datagram.hpp"
#include "protocol/nmea/observe.hpp"

namespace echotwin::server {

namespace {
// DESIGN §6: bad input is logged at a limited rate. One line per this many seconds, with the count
// of what was not logged in between.
constexpr double log_interval_s = 10.0;

std::string printable(std::string_view raw) {
  std::string out;
  for (char c : raw.substr(0, 100)) out.push_back(c >= 0x20 && c <= 0x7e ? c : '?');
  if (raw.size() > 100) out += "...";
  return out;
}
}  // namespace

namespace {
/// A real depth no sounder can report (negative, not finite or deeper than any ocean).
std::optional<std::string> implausible_depth(const protocol::Decoded& d, const core::PlausibilityLimits& l) {
  std::optional<double> depth;
  if (const auto* p = std::get_if<protocol::Dpt>(&d)) depth = p->depth_below_transducer_m;
  else if (const auto* u = std::get_if<protocol::DepthUnits>(&d)) depth = u->depth_m;
  if (depth && (!std::isfinite(*depth) || *depth < 0.0 || *depth > l.max_depth_m))
    return std::string("depth ").append(std::to_string(*depth)).append(" m outside 0..").append(std::to_string(l.max_depth_m));
  return std::nullopt;
}
}  // namespace

std::uint64_t IngestCounters::rejected_total() const {
  std::uint64_t n = 0;
  for (auto r : rejected) n += r;
  return n;
}

void Ingest::reject(protocol::ParseError e, std::string_view sender, std::string_view raw, double receive_t_s) {
  ++counters_.outcomes;
  ++counters_.rejected[static_cast<std::size_t>(e)];
  if (e == protocol::ParseError::unknown_sentence) return;  // normal traffic (GSV, MWV, ...): counted only
  if (receive_t_s - last_log_t_s_ >= log_interval_s) {
    const std::string why = e == protocol::ParseError::implausible ? " (" + last_implausible_ + ")" : std::string();
    spdlog::warn("input: {}{} from {}: '{}' ({} more rejected since the last report)", protocol::parse_error_name(e), why,
                 sender.empty() ? std::string_view("?") : sender, printable(raw), unlogged_);
    last_log_t_s_ = receive_t_s;
    unlogged_ = 0;
  } else {
    ++unlogged_;
  }
}

void Ingest::on_refused(std::string_view bytes, protocol::ParseError why, double receive_t_s, std::string_view sender) {
  ++counters_.datagrams;
  counters_.bytes += bytes.size();
  reject(why, sender, bytes, receive_t_s);
}

void Ingest::on_datagram(std::string_view bytes, double receive_t_s, std::string_view sender) {
  ++counters_.datagrams;
  counters_.bytes += bytes.size();
  if (bytes.substr(0, protocol::iec450_header.size()) == protocol::iec450_header) ++counters_.iec450_datagrams;
  // Frame leniently about the checksum; whether a missing one is allowed depends on the source,
  // which is known only once the line is read (sender, TAG s:, talker, sentence).
  protocol::FrameOptions lenient;
  lenient.allow_missing_checksum = true;
  protocol::for_each_sentence(bytes, lenient, [&](protocol::Result<protocol::TaggedSentence>&& r) {
    on_line(r, receive_t_s, sender, bytes);
  });
}

void Ingest::on_line(const protocol::Result<protocol::TaggedSentence>& r, double receive_t_s, std::string_view sender,
                     std::string_view raw) {
  using protocol::ParseError;
  if (!r) return reject(r.error(), sender, raw, receive_t_s);
  const auto& ts = *r;
  const auto& s = ts.sentence;
  const std::string_view tag_source = ts.tag ? ts.tag->source : std::string_view{};
  if (!source_filter_.empty()) {
    bool mine = false;
    for (const auto& id : source_filter_) mine = mine || id == tag_source;
    if (!mine) return reject(ParseError::source_not_allowed, sender, raw, receive_t_s);
  }
  auto decoded = protocol::decode_sentence(s);
  std::string unknown;
  std::string_view kind;
  if (decoded) {
    kind = protocol::decoded_kind(*decoded);
  } else {
    unknown = protocol::unknown_kind(s);
    kind = unknown;
  }
  const core::SourceInfo src{sender, tag_source, s.talker, kind};
  if (!s.had_checksum) {
    const auto* rule = tracker_.rule_for(src);
    if (!rule || !rule->allow_missing_checksum) return reject(ParseError::missing_checksum, sender, raw, receive_t_s);
  }
  if (!decoded) {
    if (decoded.error() == ParseError::unknown_sentence) {
      // Bounded: hostile input with ever-new formatters must not grow memory.
      if (counters_.unknown.size() >= max_unknown_kinds && !counters_.unknown.count(unknown)) unknown = "other";
      ++counters_.unknown[unknown];
    }
    return reject(decoded.error(), sender, raw, receive_t_s);
  }
  if (std::holds_alternative<protocol::Ignored>(*decoded)) {
    ++counters_.outcomes;
    ++counters_.ignored;
    ++counters_.ignored_by_kind[std::string(kind)];
    return;
  }
  // The sentence parsed completely: only now does it touch the state (never partly), and only when
  // every value in it is one a sensor can report (issue 18 item 5).
  auto obs = protocol::observations_of(*decoded, ts.tag ? &*ts.tag : nullptr);
  // A position on a local datum the last DTM converts meets the WGS 84 chart on WGS 84 (dtm.hpp).
  if (counters_.datum_shift) protocol::apply(*counters_.datum_shift, obs);
  // The limits of this source's rule (inputs.sources[].plausibility), else the scene's.
  auto why = tracker_.implausible(obs, receive_t_s, src);
  if (!why) why = implausible_depth(*decoded, tracker_.limits_for(src));
  if (why) {
    last_implausible_ = *why;
    return reject(ParseError::implausible, sender, raw, receive_t_s);
  }
  if (const auto* dtm = std::get_if<protocol::Dtm>(&*decoded)) {
    counters_.datum = dtm->local_datum.empty() ? "W84" : dtm->local_datum;
    counters_.reference_datum = dtm->reference_datum;
    counters_.datum_shift = protocol::shift_to_wgs84(*dtm);
    std::string warning = protocol::datum_warning(*dtm);
    if (!warning.empty() && warning != counters_.datum_warning) spdlog::warn("input: {}", warning);
    counters_.datum_warning = std::move(warning);
  }
  for (std::size_t i = 0; i < obs.count; ++i)
    if (obs.items[i].quantity == core::Quantity::position) {
      if (!counters_.datum_warning.empty()) ++counters_.positions_off_wgs84;
      if (counters_.datum_shift) ++counters_.positions_shifted;
    }
  const double t_s = tracker_.observe(obs, src, receive_t_s);
  if (real_depth_sink_) {
    if (const auto* d = std::get_if<protocol::Dpt>(&*decoded); d && d->depth_below_transducer_m)
      real_depth_sink_(RealDepthReading{t_s, "DPT", *d->depth_below_transducer_m, d->offset_m, std::string(s.talker),
                                        std::string(tag_source)});
    else if (const auto* u = std::get_if<protocol::DepthUnits>(&*decoded); u && u->depth_m)
      real_depth_sink_(RealDepthReading{t_s, u->formatter, *u->depth_m, std::nullopt, std::string(s.talker),
                                        std::string(tag_source)});
  }
  ++counters_.outcomes;
  ++counters_.accepted;
  ++counters_.accepted_by_kind[decoded->index()];
  if (protocol::time_unusable(*decoded)) ++counters_.time_unusable;
  if (ts.tag) ++counters_.tag_blocks;
}

}  // namespace echotwin::server
