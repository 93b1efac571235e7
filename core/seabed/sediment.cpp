#include "core/seabed/sediment.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <sstream>
#include <utility>

namespace echotwin::core {

std::string ParamRangeError::message() const {
  std::ostringstream os;
  os << parameter << " = " << value << " is outside the allowed range " << allowed;
  return os.str();
}

namespace {

std::optional<ParamRangeError> check_closed(const char* name, double v, double lo, double hi,
                                            const char* allowed) {
  if (!(v >= lo && v <= hi)) return ParamRangeError{name, allowed, v};  // also catches NaN
  return std::nullopt;
}

}  // namespace

std::optional<ParamRangeError> check_params(const SedimentParams& p) {
  if (auto e = check_closed("rho", p.density_ratio, 0.01, 10.0, "0.01 <= rho <= 10")) return e;
  if (auto e = check_closed("nu", p.sound_speed_ratio, 0.5, 5.0, "0.5 <= nu <= 5")) return e;
  if (auto e = check_closed("delta", p.loss_parameter, 0.0, 1.0, "0 <= delta <= 1")) return e;
  if (auto e = check_closed("sigma2", p.volume_parameter, 0.0, 0.1, "0 <= sigma2 <= 0.1")) return e;
  // gamma = 2 and gamma = 4 are the ends of the von Karman-type spectrum's validity (alpha = gamma/2 - 1
  // must lie strictly in (0, 1): the structure-function constant carries 1/(alpha (1 - alpha))).
  if (!(p.spectral_exponent > 2.0 && p.spectral_exponent < 4.0))
    return ParamRangeError{"gamma", "2 < gamma < 4", p.spectral_exponent};
  if (!(p.spectral_strength_cm4 > 0.0 && p.spectral_strength_cm4 <= 10.0))
    return ParamRangeError{"w2_cm4", "0 < w2_cm4 <= 10", p.spectral_strength_cm4};
  return std::nullopt;
}

std::optional<ParamRangeError> check_frequency_hz(double frequency_hz) {
  return check_closed("frequency_hz", frequency_hz, 100.0, 1.0e7, "100 <= frequency_hz <= 1e7");
}

std::optional<ParamRangeError> check_sound_speed_mps(double sound_speed_mps) {
  return check_closed("sound_speed_mps", sound_speed_mps, 1000.0, 2000.0, "1000 <= sound_speed_mps <= 2000");
}

// + 0.0 turns the -0 of 1 mm into +0 for printing.
double grain_size_phi_from_mm(double diameter_mm) { return -std::log2(diameter_mm) + 0.0; }

SedimentParams params_from_grain_size_phi(double mz) {
  // APL-UW TR 9407 §IV.A.4 regressions as ported from CASS V4.2 gsiz2des (jackson-model.md §2).
  SedimentParams p;
  if (mz < 1.0) {
    p.density_ratio = 2.3139 - 0.17057 * mz + 0.007797 * mz * mz;
    p.sound_speed_ratio = 1.2778 - 0.056452 * mz + 0.002709 * mz * mz;
  } else if (mz < 5.3) {
    p.density_ratio = 3.0455 - 1.1069031 * mz + 0.2290201 * mz * mz - 0.0165406 * mz * mz * mz;
    p.sound_speed_ratio = 1.3425 - 0.1382798 * mz + 0.0213937 * mz * mz - 0.0014881 * mz * mz * mz;
  } else {
    p.density_ratio = 1.1565 - 0.0012973 * mz;
    p.sound_speed_ratio = 1.0019 - 0.0024324 * mz;
  }
  // Attenuation slope k_p in dB/(m kHz).
  double kp;
  if (mz < 0.0) kp = 0.4556;
  else if (mz < 2.6) kp = 0.4556 + 0.0245 * mz;
  else if (mz < 4.5) kp = 0.1978 + 0.1245 * mz;
  else if (mz < 6.0) kp = 8.0399 - 2.5228 * mz + 0.20098 * mz * mz;
  else if (mz < 9.5) kp = 0.9431 - 0.2041 * mz + 0.0117 * mz * mz;
  else kp = 0.0601;
  // delta = alpha[dB/m] * c / (40 pi f log10 e) with alpha = k_p f[kHz]; the frequency cancels.
  // c_ref = 1528 m/s is the handbook's reference water sound speed (reproduces TR 9407 Table 2).
  constexpr double c_ref_mps = 1528.0;
  p.loss_parameter = kp * p.sound_speed_ratio * c_ref_mps * std::numbers::ln10 / (40000.0 * std::numbers::pi);
  p.volume_parameter = mz < 5.5 ? 0.002 : 0.001;
  p.spectral_exponent = 3.25;
  if (mz < 5.0) {
    const double r = (2.03846 - 0.26923 * mz) / (1.0 + 0.076923 * mz);
    p.spectral_strength_cm4 = 0.00207 * r * r;
  } else {
    p.spectral_strength_cm4 = 0.00207 * 0.5 * 0.5;
  }
  return p;
}

namespace {

SedimentParams rock_like(double rho, double nu, double delta, double w2) {
  return SedimentParams{rho, nu, delta, 0.002, 3.25, w2};
}

Sediment from_mz(std::string name, std::string catalogue, double mz, std::string source) {
  return Sediment{std::move(name), std::move(catalogue), mz, params_from_grain_size_phi(mz), std::move(source)};
}

std::vector<Sediment> build_catalogue() {
  std::vector<Sediment> c;
  const std::string tr9407_rock = "APL-UW TR 9407 Table 2 (rock row), seed Table 3";
  const std::string regress = "APL-UW TR 9407 grain-size regressions at the seed's grain size";
  // --- seed: the eight classes of Li et al. 2024 Table 3, in its Fig. 8 order.
  c.push_back({"rock", "seed", std::nullopt, rock_like(2.5, 2.5, 0.01374, 0.01862), tr9407_rock});
  // Not a TR 9407 row (jackson-model.md §4.3): kept as the seed prints it.
  c.push_back({"sand-gravel", "seed", std::nullopt, rock_like(2.5, 1.5, 0.014, 0.014),
               "seed Table 3 as printed (not a TR 9407 class)"});
  c.push_back(from_mz("very-coarse-sand", "seed", grain_size_phi_from_mm(2.0), regress + " (2.0 mm)"));
  c.push_back(from_mz("coarse-sand", "seed", grain_size_phi_from_mm(1.0), regress + " (1.0 mm; seed: open sand)"));
  c.push_back(from_mz("medium-sand", "seed", grain_size_phi_from_mm(0.5), regress + " (0.5 mm)"));
  c.push_back(from_mz("fine-sand", "seed", grain_size_phi_from_mm(0.25), regress + " (0.25 mm)"));
  c.push_back(from_mz("silt", "seed", grain_size_phi_from_mm(0.02), regress + " (0.02 mm; seed: mucky)"));
  c.push_back(from_mz("clay", "seed", grain_size_phi_from_mm(0.002), regress + " (0.002 mm)"));

  // --- apl: TR 9407 classes. Names follow the Table 2 transcription in org-arl/UnderwaterAcoustics.jl
  // (M_z positions checked against the regressions); M_z 8.5 has no name there.
  static constexpr std::array<std::pair<double, const char*>, 21> apl_names{{
      {-1.0, "apl-sandy-gravel"},     {-0.5, "apl-very-coarse-sand"}, {0.0, "apl-muddy-sandy-gravel"},
      {0.5, "apl-coarse-sand"},       {1.0, "apl-gravelly-muddy-sand"}, {1.5, "apl-medium-sand"},
      {2.0, "apl-muddy-gravel"},      {2.5, "apl-fine-sand"},         {3.0, "apl-muddy-sand"},
      {3.5, "apl-very-fine-sand"},    {4.0, "apl-clayey-sand"},       {4.5, "apl-coarse-silt"},
      {5.0, "apl-sandy-silt"},        {5.5, "apl-medium-silt"},       {6.0, "apl-sandy-mud"},
      {6.5, "apl-fine-silt"},         {7.0, "apl-sandy-clay"},        {7.5, "apl-very-fine-silt"},
      {8.0, "apl-silty-clay"},        {8.5, "apl-mz-8.5"},            {9.0, "apl-clay"},
  }};
  c.push_back({"apl-rough-rock", "apl", std::nullopt, rock_like(2.5, 2.5, 0.01374, 0.20693),
               "APL-UW TR 9407 Table 2 rough rock; w2 from the CASS port"});
  c.push_back({"apl-rock", "apl", std::nullopt, rock_like(2.5, 2.5, 0.01374, 0.01862), "APL-UW TR 9407 Table 2"});
  c.push_back({"apl-cobble", "apl", std::nullopt, rock_like(2.5, 1.8, 0.01374, 0.016), "APL-UW TR 9407 Table 2"});
  for (const auto& [mz, name] : apl_names)
    c.push_back(from_mz(name, "apl", mz, "APL-UW TR 9407 grain-size regressions"));

  // --- seed-table3: Li et al. 2024 Table 3 exactly as printed ("5.175 x 104" read as 5.175e-4 cm^4).
  const std::string printed = "seed Table 3 as printed";
  auto t3 = [&](const char* name, double d_mm, double rho, double nu, double delta, double s2, double w2) {
    c.push_back({name, "seed-table3", d_mm > 0 ? std::optional<double>(grain_size_phi_from_mm(d_mm)) : std::nullopt,
                 SedimentParams{rho, nu, delta, s2, 3.25, w2}, printed});
  };
  t3("seed-rock", 0, 2.5, 2.5, 0.01374, 0.002, 0.01862);
  t3("seed-sand-gravel", 0, 2.5, 1.5, 0.014, 0.002, 0.014);
  t3("seed-very-coarse-sand", 2.0, 2.492159, 1.286925, 0.0164595, 0.002, 0.01293447);
  t3("seed-open-sand", 1.0, 2.3139, 1.2278, 0.01566176, 0.002, 0.008601511);
  t3("seed-medium-sand", 0.5, 2.151217, 1.174087, 0.0157149, 0.002, 0.00558833);
  t3("seed-fine-sand", 0.25, 1.615902, 1.139692, 0.01610051, 0.002, 0.0035);
  t3("seed-mucky", 0.02, 1.149182, 0.9881798, 0.005651104, 0.001, 5.175e-4);
  t3("seed-clay", 0.002, 1.144875, 0.9801043, 0.0014725417, 0.001, 5.175e-4);
  return c;
}

const std::vector<Sediment>& catalogue() {
  static const std::vector<Sediment> c = build_catalogue();
  return c;
}

constexpr std::array<std::pair<std::string_view, std::string_view>, 6> kAliases{{
    {"open-sand", "coarse-sand"},
    {"mucky", "silt"},
    {"gravel", "sand-gravel"},
    {"sandy-gravel", "sand-gravel"},
    {"pebbles", "apl-cobble"},
    {"cobble", "apl-cobble"},
}};

}  // namespace

std::span<const Sediment> sediment_catalogue() { return catalogue(); }

std::span<const Sediment> seed_sediments() { return std::span<const Sediment>(catalogue()).first(8); }

std::span<const std::pair<std::string_view, std::string_view>> sediment_aliases() { return kAliases; }

std::string normalise_sediment_name(std::string_view name) {
  std::string out;
  out.reserve(name.size());
  for (std::size_t i = 0; i < name.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(name[i]);
    // U+2013 EN DASH and U+2014 EM DASH are E2 80 93 / E2 80 94 in UTF-8 (the seed writes "sand–gravel").
    if (ch == 0xE2 && i + 2 < name.size() && static_cast<unsigned char>(name[i + 1]) == 0x80 &&
        (static_cast<unsigned char>(name[i + 2]) == 0x93 || static_cast<unsigned char>(name[i + 2]) == 0x94)) {
      out.push_back('-');
      i += 2;
    } else if (ch == ' ' || ch == '_') {
      out.push_back('-');
    } else if (ch >= 'A' && ch <= 'Z') {
      out.push_back(static_cast<char>(ch - 'A' + 'a'));
    } else {
      out.push_back(static_cast<char>(ch));
    }
  }
  return out;
}

const Sediment* find_sediment(std::string_view name) {
  std::string n = normalise_sediment_name(name);
  for (const auto& [alias, canonical] : kAliases)
    if (n == alias) n = std::string(canonical);
  for (const auto& s : catalogue())
    if (s.name == n) return &s;
  return nullptr;
}

}  // namespace echotwin::core
