// Signed instructor commands on the DDS bus (server/bus/auth.hpp): the HMAC against RFC 4231's
// test vector, and every refusal; signed own-ship states the same way.

#include <gtest/gtest.h>

#ifdef ECHOTWIN_WITH_DDS
#include "server/bus/auth.hpp"

#include <cmath>
#include <limits>

using namespace echotwin::bus;

TEST(BusAuth, HmacSha256MatchesRfc4231) {
  // RFC 4231 section 4.3, test case 2: key "Jefe", data "what do ya want for nothing?".
  EXPECT_EQ(hmac_sha256_hex("Jefe", "what do ya want for nothing?"),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
}

TEST(BusAuth, OnlyACommandSignedWithTheTokenAndFreshIsAccepted) {
  const std::string token = "instructor-station-7";
  const double t = 1797163230.25;
  const std::string auth = sign_command(token, "OWN1", 42, t, "settings", R"({"gain":3})");
  EXPECT_EQ(command_refusal(token, "OWN1", 42, t, "settings", R"({"gain":3})", auth, t + 1.0), "");
  // Any field changed, the signature no longer fits: a sniffer cannot re-aim a command.
  EXPECT_NE(command_refusal(token, "OWN2", 42, t, "settings", R"({"gain":3})", auth, t), "");
  EXPECT_NE(command_refusal(token, "OWN1", 43, t, "settings", R"({"gain":3})", auth, t), "");
  EXPECT_NE(command_refusal(token, "OWN1", 42, t, "settings", R"({"gain":0})", auth, t), "");
  EXPECT_NE(command_refusal(token, "OWN1", 42, t, "transducer_failure", R"({"gain":3})", auth, t), "");
  EXPECT_NE(command_refusal(token, "OWN1", 42, t + 1.0, "settings", R"({"gain":3})", auth, t), "");
  // Unsigned, wrongly signed, no token at the daemon, a replay after the window.
  EXPECT_NE(command_refusal(token, "OWN1", 42, t, "settings", R"({"gain":3})", "", t).find("not signed"), std::string::npos);
  EXPECT_NE(command_refusal("other-token", "OWN1", 42, t, "settings", R"({"gain":3})", auth, t).find("wrong signature"),
            std::string::npos);
  EXPECT_NE(command_refusal("", "OWN1", 42, t, "settings", R"({"gain":3})", auth, t).find("no control_token"),
            std::string::npos);
  EXPECT_NE(command_refusal(token, "OWN1", 42, t, "settings", R"({"gain":3})", auth, t + command_max_age_s + 1.0)
                .find("30 s"),
            std::string::npos);
  EXPECT_EQ(command_refusal(token, "OWN1", 42, t, "settings", R"({"gain":3})", auth, t - command_max_age_s + 1.0), "");
}

TEST(BusAuth, AnOwnShipStateIsTakenSignedAndFreshWhenATokenIsSet) {
  const std::string token = "bus-exercise-token";
  const double t = 1797163230.25, nan = std::numeric_limits<double>::quiet_NaN();
  StateFields f{t, 50.1, -10.13, 90.0, 8.0, 90.0, nan, nan, 1.5, nan, nan};
  const std::string auth = sign_state(token, "OWN1", "BRIDGE1", f);
  EXPECT_EQ(state_refusal(token, "OWN1", "BRIDGE1", f, auth, t + 1.0), "");
  // No token at the daemon: unsigned states are taken, as before.
  EXPECT_EQ(state_refusal("", "OWN1", "BRIDGE1", f, "", t), "");
  EXPECT_NE(state_refusal(token, "OWN1", "BRIDGE1", f, "", t).find("not signed"), std::string::npos);
  EXPECT_NE(state_refusal("guessed", "OWN1", "BRIDGE1", f, auth, t).find("wrong signature"), std::string::npos);
  // Every field is signed: another ship, source, position or a given roll breaks the signature.
  EXPECT_NE(state_refusal(token, "OWN2", "BRIDGE1", f, auth, t), "");
  EXPECT_NE(state_refusal(token, "OWN1", "BRIDGE2", f, auth, t), "");
  for (std::size_t i = 0; i < f.size(); ++i) {
    StateFields g = f;
    g[i] = std::isfinite(g[i]) ? std::nextafter(g[i], 1e300) : 0.0;  // one ulp off, or a NaN filled in
    EXPECT_NE(state_refusal(token, "OWN1", "BRIDGE1", g, auth, t), "") << "field " << i;
  }
  // A NaN of another bit pattern is the same "not given".
  StateFields neg = f;
  neg[6] = -nan;
  EXPECT_EQ(state_refusal(token, "OWN1", "BRIDGE1", neg, auth, t), "");
  // A replay after the window, and a signed state without a time, are refused.
  EXPECT_NE(state_refusal(token, "OWN1", "BRIDGE1", f, auth, t + command_max_age_s + 1.0).find("30 s"), std::string::npos);
  StateFields untimed = f;
  untimed[0] = nan;
  EXPECT_NE(state_refusal(token, "OWN1", "BRIDGE1", untimed, sign_state(token, "OWN1", "BRIDGE1", untimed), t), "");
}
#endif
