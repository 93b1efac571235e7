#include "server/bus/auth.hpp"

#include <cmath>
#include <cstdio>

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

namespace echotwin::bus {

std::string command_signing_text(std::string_view ship_id, std::uint64_t command_number, double t_s,
                                 std::string_view command, std::string_view args_json) {
  char t[64];
  std::snprintf(t, sizeof t, "%.3f", t_s);
  std::string s = "echotwin-bus-command/1\n";
  s.append(ship_id).append("\n").append(std::to_string(command_number)).append("\n").append(t).append("\n");
  s.append(command).append("\n").append(args_json);
  return s;
}

std::string hmac_sha256_hex(std::string_view key, std::string_view text) {
  unsigned char mac[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), reinterpret_cast<const unsigned char*>(text.data()),
       text.size(), mac, &len);
  static constexpr char digits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * len);
  for (unsigned int i = 0; i < len; ++i) {
    hex += digits[mac[i] >> 4];
    hex += digits[mac[i] & 15];
  }
  return hex;
}

std::string sign_command(std::string_view token, std::string_view ship_id, std::uint64_t command_number, double t_s,
                         std::string_view command, std::string_view args_json) {
  return hmac_sha256_hex(token, command_signing_text(ship_id, command_number, t_s, command, args_json));
}

std::string state_signing_text(std::string_view ship_id, std::string_view source_id, const StateFields& fields) {
  std::string s = "echotwin-bus-state/1\n";
  s.append(ship_id).append("\n").append(source_id);
  char v[64];
  for (double f : fields) {
    if (std::isfinite(f)) std::snprintf(v, sizeof v, "%.17g", f);
    else std::snprintf(v, sizeof v, "nan");  // NaN's sign and payload, and infinities, are all "not given"
    s.append("\n").append(v);
  }
  return s;
}

std::string sign_state(std::string_view token, std::string_view ship_id, std::string_view source_id,
                       const StateFields& fields) {
  return hmac_sha256_hex(token, state_signing_text(ship_id, source_id, fields));
}

namespace {
bool same_mac(std::string_view got, const std::string& want) {
  // Compared in constant time: the time taken says nothing of how much of a guess was right.
  return got.size() == want.size() && CRYPTO_memcmp(got.data(), want.data(), want.size()) == 0;
}
}  // namespace

std::string state_refusal(std::string_view token, std::string_view ship_id, std::string_view source_id,
                          const StateFields& fields, std::string_view auth, double now_s) {
  if (token.empty()) return {};
  if (auth.empty()) return "not authenticated: the own-ship state is not signed (auth empty)";
  if (!same_mac(auth, sign_state(token, ship_id, source_id, fields))) return "not authenticated: wrong signature";
  const double t_s = fields[0];
  if (!std::isfinite(t_s) || std::abs(t_s - now_s) > command_max_age_s)
    return "not authenticated: t_s not given or more than 30 s from the daemon's clock (a replay, or a clock far off)";
  return {};
}

std::string command_refusal(std::string_view token, std::string_view ship_id, std::uint64_t command_number, double t_s,
                            std::string_view command, std::string_view args_json, std::string_view auth, double now_s) {
  if (token.empty()) return "not authenticated: this daemon has no control_token, so it takes no bus commands";
  if (auth.empty()) return "not authenticated: the command is not signed (auth empty)";
  if (!same_mac(auth, sign_command(token, ship_id, command_number, t_s, command, args_json)))
    return "not authenticated: wrong signature";
  if (!std::isfinite(t_s) || std::abs(t_s - now_s) > command_max_age_s)
    return "not authenticated: t_s is more than 30 s from the daemon's clock (a replay, or a clock far off)";
  return {};
}

}  // namespace echotwin::bus
