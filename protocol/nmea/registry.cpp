#include "protocol/nmea/registry.hpp"

#include <array>
#include <iterator>
#include <type_traits>

namespace echotwin::protocol {

namespace {

template <class T, class V>
struct IndexIn;
template <class T, class... Ts>
struct IndexIn<T, std::variant<Ts...>> {
  static constexpr std::size_t value = [] {
    std::size_t i = 0;
    (void)((std::is_same_v<T, Ts> ? true : (++i, false)) || ...);
    return i;
  }();
};
template <class T>
constexpr std::size_t index_of = IndexIn<T, Decoded>::value;
static_assert(index_of<Gga> == 0 && index_of<Ignored> == std::variant_size_v<Decoded> - 1);

template <class T, Result<T> (*Parse)(const Sentence&)>
Result<Decoded> lift(const Sentence& s) {
  auto r = Parse(s);
  if (!r) return r.error();
  return Decoded(std::move(r).value());
}

/// A decoded kind recognised by its formatter.
template <class T, Result<T> (*Parse)(const Sentence&)>
constexpr SentenceRow row(std::string_view name, std::string_view observes) {
  return SentenceRow{name, name, nullptr, &lift<T, Parse>, index_of<T>, observes};
}
/// A decoded proprietary kind, recognised by a test of its address and fields.
template <class T, Result<T> (*Parse)(const Sentence&)>
constexpr SentenceRow proprietary(std::string_view name, bool (*is)(const Sentence&), std::string_view observes) {
  return SentenceRow{name, {}, is, &lift<T, Parse>, index_of<T>, observes};
}
/// A kind we know carries nothing for a sounder.
constexpr SentenceRow ignored(std::string_view name) {
  return SentenceRow{name, name, nullptr, nullptr, index_of<Ignored>, ""};
}

constexpr std::array rows{
    row<Gga, parse_gga>("GGA", "position, time of day"),
    row<Rmc, parse_rmc>("RMC", "position, sog, cog, time of day, date"),
    row<Hdt, parse_hdt>("HDT", "heading"),
    row<Vtg, parse_vtg>("VTG", "cog, sog"),
    row<Xdr, parse_xdr>("XDR", "roll, pitch"),
    row<Gll, parse_gll>("GLL", "position, time of day"),
    row<Hdg, parse_hdg>("HDG", "heading (magnetic + deviation + variation)"),
    row<Rot, parse_rot>("ROT", "rate of turn"),
    row<Zda, parse_zda>("ZDA", "time, date"),
    row<Ths, parse_ths>("THS", "heading"),
    row<Vhw, parse_vhw>("VHW", "heading, stw"),
    row<Gns, parse_gns>("GNS", "position, time of day"),
    row<Hrm, parse_hrm>("HRM", "roll (heel)"),
    row<Dpt, parse_dpt>("DPT", "the real sounder's depth (twin configuration)"),
    row<DepthUnits, parse_depth_units>("DBT", "the real sounder's depth (twin configuration)"),
    row<DepthUnits, parse_depth_units>("DBS", "the real sounder's depth (twin configuration)"),
    row<DepthUnits, parse_depth_units>("DBK", "the real sounder's depth (twin configuration)"),
    row<Dtm, parse_dtm>("DTM", "the datum of the positions (a warning when not WGS 84)"),
    row<Alr, parse_alr>("ALR", ""),
    row<Hbt, parse_hbt>("HBT", ""),
    proprietary<Psxn23, parse_psxn23>("PSXN23", is_psxn23, "heading, roll, pitch, heave"),
    proprietary<Pashr, parse_pashr>("PASHR", is_pashr_attitude, "time of day, heading, roll, pitch, heave"),
    proprietary<PfecGpatt, parse_pfec_gpatt>("PFEC_GPATT", is_pfec_gpatt, "heading, pitch, roll"),
    // Known, and nothing for a sounder. Bridge Command sends RSA, RPM, TTM and !AIVDM beside its
    // navigation sentences (docs/integration.md); the rest are a bridge's routes, targets and
    // satellites.
    ignored("RPM"), ignored("RSA"), ignored("TTM"), ignored("TLL"), ignored("TLB"), ignored("OSD"),
    ignored("RSD"), ignored("VDM"), ignored("VDO"), ignored("XTE"), ignored("APB"), ignored("RMB"),
    ignored("BOD"), ignored("BWC"), ignored("WPL"), ignored("RTE"), ignored("AAM"), ignored("GSV"),
    ignored("GSA"), ignored("GST"),
};

}  // namespace

std::span<const SentenceRow> sentence_rows() { return rows; }

const SentenceRow* find_row(const Sentence& s) {
  if (s.proprietary()) {
    for (const auto& r : rows)
      if (r.proprietary && r.proprietary(s)) return &r;
    return nullptr;
  }
  for (const auto& r : rows)
    if (!r.formatter.empty() && r.formatter == s.formatter) return &r;
  return nullptr;
}

Result<Decoded> decode_sentence(const Sentence& s) {
  const SentenceRow* r = find_row(s);
  if (!r) return ParseError::unknown_sentence;
  if (r->ignored()) return Decoded(Ignored{r->name});
  return r->decode(s);
}

std::string_view decoded_kind(const Decoded& d) {
  if (const auto* i = std::get_if<Ignored>(&d)) return i->kind;
  if (const auto* u = std::get_if<DepthUnits>(&d)) {
    for (const auto& r : rows)
      if (r.index == d.index() && r.name == u->formatter) return r.name;
  }
  for (const auto& r : rows)
    if (r.index == d.index()) return r.name;
  return "unknown";
}

std::string_view decoded_index_name(std::size_t index) {
  // The names of the rows of each alternative joined by '_', built once (metrics labels).
  static const auto names = [] {
    std::array<std::string, std::variant_size_v<Decoded>> n;
    for (const auto& r : rows) {
      if (r.ignored()) continue;
      auto& s = n[r.index];
      if (!s.empty()) s += '_';
      s += r.name;
    }
    n[index_of<Ignored>] = "ignored";
    return n;
  }();
  return index < names.size() ? std::string_view(names[index]) : std::string_view("unknown");
}

bool time_unusable(const Decoded& d) {
  return std::visit(
      [](const auto& v) {
        if constexpr (requires { v.time_unusable; }) return v.time_unusable;
        else return false;
      },
      d);
}

std::string unknown_kind(const Sentence& s) {
  if (!s.proprietary()) return std::string(s.formatter);
  std::string k(s.address);
  // $PFEC, $PSXN and $PASHR carry their real sentence id in field 1.
  if ((s.address == "PFEC" || s.address == "PSXN" || s.address == "PASHR") && !s.field(0).empty() &&
      s.field(0).size() <= 6) {
    k += ',';
    k.append(s.field(0));
  }
  return k;
}

}  // namespace echotwin::protocol
