#include "protocol/nmea/decode.hpp"

#include <iterator>

namespace echotwin::protocol {

namespace {
template <class T>
Result<Decoded> lift(Result<T> r) {
  if (!r) return r.error();
  return Decoded(std::move(r).value());
}
}  // namespace

Result<Decoded> decode_sentence(const Sentence& s) {
  if (s.proprietary()) {
    if (is_psxn23(s)) return lift(parse_psxn23(s));
    if (is_pashr_attitude(s)) return lift(parse_pashr(s));
    if (is_pfec_gpatt(s)) return lift(parse_pfec_gpatt(s));
    return ParseError::unknown_sentence;
  }
  const std::string_view f = s.formatter;
  // Roughly in order of how often bridges send them.
  if (f == "GGA") return lift(parse_gga(s));
  if (f == "RMC") return lift(parse_rmc(s));
  if (f == "HDT") return lift(parse_hdt(s));
  if (f == "VTG") return lift(parse_vtg(s));
  if (f == "XDR") return lift(parse_xdr(s));
  if (f == "GLL") return lift(parse_gll(s));
  if (f == "HDG") return lift(parse_hdg(s));
  if (f == "ROT") return lift(parse_rot(s));
  if (f == "ZDA") return lift(parse_zda(s));
  if (f == "THS") return lift(parse_ths(s));
  if (f == "VHW") return lift(parse_vhw(s));
  if (f == "GNS") return lift(parse_gns(s));
  if (f == "HRM") return lift(parse_hrm(s));
  if (f == "DPT") return lift(parse_dpt(s));
  if (f == "DBT" || f == "DBS" || f == "DBK") return lift(parse_depth_units(s));
  if (f == "ALR") return lift(parse_alr(s));
  if (f == "HBT") return lift(parse_hbt(s));
  return ParseError::unknown_sentence;
}

std::string_view decoded_kind(const Decoded& d) {
  struct V {
    std::string_view operator()(const Gga&) const { return "GGA"; }
    std::string_view operator()(const Rmc&) const { return "RMC"; }
    std::string_view operator()(const Gll&) const { return "GLL"; }
    std::string_view operator()(const Gns&) const { return "GNS"; }
    std::string_view operator()(const Hdt&) const { return "HDT"; }
    std::string_view operator()(const Hdg&) const { return "HDG"; }
    std::string_view operator()(const Ths&) const { return "THS"; }
    std::string_view operator()(const Vtg&) const { return "VTG"; }
    std::string_view operator()(const Vhw&) const { return "VHW"; }
    std::string_view operator()(const Rot&) const { return "ROT"; }
    std::string_view operator()(const Zda&) const { return "ZDA"; }
    std::string_view operator()(const Xdr&) const { return "XDR"; }
    std::string_view operator()(const Psxn23&) const { return "PSXN23"; }
    std::string_view operator()(const Pashr&) const { return "PASHR"; }
    std::string_view operator()(const PfecGpatt&) const { return "PFEC_GPATT"; }
    std::string_view operator()(const Hrm&) const { return "HRM"; }
    std::string_view operator()(const Dpt&) const { return "DPT"; }
    std::string_view operator()(const DepthUnits& u) const {
      return u.formatter == "DBS" ? "DBS" : u.formatter == "DBK" ? "DBK" : "DBT";
    }
    std::string_view operator()(const Alr&) const { return "ALR"; }
    std::string_view operator()(const Hbt&) const { return "HBT"; }
  };
  return std::visit(V{}, d);
}

std::string_view decoded_index_name(std::size_t index) {
  static constexpr std::string_view names[] = {"GGA", "RMC", "GLL",    "GNS",   "HDT",        "HDG", "THS",
                                               "VTG", "VHW", "ROT",    "ZDA",   "XDR",        "PSXN23", "PASHR",
                                               "PFEC_GPATT", "HRM", "DPT", "DBT_DBS_DBK", "ALR", "HBT"};
  static_assert(std::size(names) == std::variant_size_v<Decoded>);
  return index < std::size(names) ? names[index] : "unknown";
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
