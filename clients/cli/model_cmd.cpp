// echotwin model: the Jackson / APL-UW seabed backscatter model from the command line (DESIGN §5.6).
//   model backscatter  S_b against grazing angle for one sediment (CSV or JSON)
//   model sediments    the sediment catalogues with every parameter
//   model plot         S_b against grazing angle for a catalogue, as SVG (the seed's Fig. 8)
// Bad arguments exit with status 2 after a message naming the argument and its allowed range.

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clients/cli/command.hpp"
#include "core/seabed/backscatter_table.hpp"
#include "core/seabed/display_alpha.hpp"
#include "core/seabed/jackson.hpp"
#include "core/seabed/sediment.hpp"

namespace echotwin::cli {

namespace {

using core::SedimentParams;

/// Prints "echotwin model <sub>: <message>" and ends with status 2.
[[noreturn]] void bad_argument(const std::string& sub, const std::string& message) {
  std::cerr << "echotwin model " << sub << ": " << message << "\n";
  throw ExitStatus{2};
}

/// A finite number, the whole string; otherwise nullopt.
std::optional<double> parse_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v)) return std::nullopt;
  return v;
}

double require_number(const std::string& sub, const std::string& option, const std::string& text,
                      const std::string& allowed) {
  const auto v = parse_number(text);
  if (!v) bad_argument(sub, option + ": '" + text + "' is not a finite number (allowed: " + allowed + ")");
  return *v;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream is(s);
  while (std::getline(is, cur, sep)) out.push_back(cur);
  if (!s.empty() && s.back() == sep) out.push_back("");
  return out;
}

/// "--grazing-deg LIST": comma-separated values and start:stop:step ranges, each in [0, 90].
std::vector<double> parse_angle_list(const std::string& sub, const std::string& list) {
  const std::string allowed = "angles in [0, 90] deg, as values and start:stop:step ranges separated by commas";
  std::vector<double> out;
  if (list.empty()) bad_argument(sub, "--grazing-deg: empty list (" + allowed + ")");
  for (const std::string& item : split(list, ',')) {
    const auto parts = split(item, ':');
    std::vector<double> vals;
    for (const auto& p : parts) vals.push_back(require_number(sub, "--grazing-deg", p, allowed));
    auto in_range = [&](double g) {
      if (!(g >= 0.0 && g <= 90.0))
        bad_argument(sub, "--grazing-deg: angle " + parts[0] + " ... is outside [0, 90] deg (" + allowed + ")");
    };
    if (vals.size() == 1) {
      if (!(vals[0] >= 0.0 && vals[0] <= 90.0))
        bad_argument(sub, "--grazing-deg: angle " + item + " is outside the allowed range [0, 90] deg");
      out.push_back(vals[0]);
    } else if (vals.size() == 3) {
      const double start = vals[0], stop = vals[1], step = vals[2];
      if (!(step > 0.0)) bad_argument(sub, "--grazing-deg: range '" + item + "' needs a step > 0 (" + allowed + ")");
      if (stop < start) bad_argument(sub, "--grazing-deg: range '" + item + "' has stop < start (" + allowed + ")");
      in_range(start);
      if (!(stop <= 90.0)) bad_argument(sub, "--grazing-deg: range '" + item + "' ends outside the allowed range [0, 90] deg");
      const double n = std::floor((stop - start) / step + 1e-9);
      if (n > 1e6) bad_argument(sub, "--grazing-deg: range '" + item + "' has more than 1e6 angles");
      for (long i = 0; i <= static_cast<long>(n); ++i) out.push_back(std::min(stop, start + static_cast<double>(i) * step));
    } else {
      bad_argument(sub, "--grazing-deg: '" + item + "' is neither a value nor start:stop:step (" + allowed + ")");
    }
  }
  return out;
}

/// "--params rho=..,nu=..,delta=..,sigma2=..,gamma=..,w2_cm4=..": all six, nothing else.
SedimentParams parse_params(const std::string& sub, const std::string& text) {
  SedimentParams p;
  bool seen[6] = {false, false, false, false, false, false};
  const char* keys[6] = {"rho", "nu", "delta", "sigma2", "gamma", "w2_cm4"};
  double* fields[6] = {&p.density_ratio, &p.sound_speed_ratio, &p.loss_parameter, &p.volume_parameter,
                       &p.spectral_exponent, &p.spectral_strength_cm4};
  for (const std::string& kv : split(text, ',')) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) bad_argument(sub, "--params: '" + kv + "' is not key=value (keys: rho, nu, delta, sigma2, gamma, w2_cm4)");
    const std::string key = kv.substr(0, eq);
    int idx = -1;
    for (int i = 0; i < 6; ++i)
      if (key == keys[i]) idx = i;
    if (idx < 0) bad_argument(sub, "--params: unknown key '" + key + "' (keys: rho, nu, delta, sigma2, gamma, w2_cm4)");
    const auto v = parse_number(kv.substr(eq + 1));
    if (!v) {
      // Name the allowed range: probe check_params with this one field NaN in an otherwise valid set.
      SedimentParams probe = core::find_sediment("fine-sand")->params;
      double* probe_fields[6] = {&probe.density_ratio, &probe.sound_speed_ratio, &probe.loss_parameter,
                                 &probe.volume_parameter, &probe.spectral_exponent, &probe.spectral_strength_cm4};
      *probe_fields[idx] = std::nan("");
      const auto e = core::check_params(probe);
      bad_argument(sub, "--params: " + key + " = '" + kv.substr(eq + 1) + "' is not a finite number (allowed: " +
                            (e ? e->allowed : std::string("a finite number")) + ")");
    }
    *fields[idx] = *v;
    seen[idx] = true;
  }
  for (int i = 0; i < 6; ++i)
    if (!seen[i]) bad_argument(sub, std::string("--params: missing ") + keys[i] + " (give all of rho, nu, delta, sigma2, gamma, w2_cm4)");
  if (auto e = core::check_params(p)) bad_argument(sub, "--params: " + e->message());
  return p;
}

std::string known_sediment_names() {
  std::string s;
  for (const auto& sed : core::seed_sediments()) s += (s.empty() ? "" : ", ") + sed.name;
  return s + "; aliases open-sand, mucky, gravel; and the apl-* and seed-* entries of `echotwin model sediments`";
}

const core::Sediment& require_sediment(const std::string& sub, const std::string& name) {
  const core::Sediment* s = core::find_sediment(name);
  if (!s) bad_argument(sub, "--sediment: unknown sediment '" + name + "' (known: " + known_sediment_names() + ")");
  return *s;
}

core::JacksonModel require_model(const std::string& sub, const SedimentParams& p, double f, double c) {
  auto m = core::JacksonModel::create(p, f, c);
  if (!m) {
    const auto e = m.error();
    const std::string opt = e.parameter == "frequency_hz"      ? "--frequency-hz"
                            : e.parameter == "sound_speed_mps" ? "--sound-speed-mps"
                                                               : "--params";
    bad_argument(sub, opt + ": " + e.message());
  }
  return *m;
}

std::string fmt(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

nlohmann::json params_json(const SedimentParams& p) {
  return {{"rho", p.density_ratio},  {"nu", p.sound_speed_ratio},   {"delta", p.loss_parameter},
          {"sigma2", p.volume_parameter}, {"gamma", p.spectral_exponent}, {"w2_cm4", p.spectral_strength_cm4}};
}

// ---------------------------------------------------------------- backscatter

struct BackscatterArgs {
  std::string sediment, params, frequency = "", grazing, sound_speed = "1500", method = "exact", format = "csv";
};

void run_backscatter(const BackscatterArgs& a) {
  const std::string sub = "backscatter";
  if (a.sediment.empty() == a.params.empty()) bad_argument(sub, "give exactly one of --sediment NAME and --params k=v,...");
  const SedimentParams p = a.sediment.empty() ? parse_params(sub, a.params) : require_sediment(sub, a.sediment).params;
  const double f = require_number(sub, "--frequency-hz", a.frequency, "100 <= frequency_hz <= 1e7");
  const double c = require_number(sub, "--sound-speed-mps", a.sound_speed, "1000 <= sound_speed_mps <= 2000");
  const auto angles = parse_angle_list(sub, a.grazing);
  const core::JacksonModel m = require_model(sub, p, f, c);
  std::unique_ptr<core::BackscatterTable> table;
  if (a.method == "table") table = std::make_unique<core::BackscatterTable>(m);

  // The table holds S_b only: with --method table the interface and volume columns are exact.
  auto db_or_empty = [](double v) { return v <= core::no_return_sb_db ? std::string() : fmt(v, 6); };
  if (a.format == "csv") {
    std::cout << "grazing_deg,sb_db,interface_db,volume_db\n";
    for (const double g : angles) {
      const auto t = m.terms(g);
      const double sb = table ? table->sb_db(g) : t.sb_db;
      std::cout << fmt(g, 6) << ',' << db_or_empty(sb) << ',' << db_or_empty(t.interface_db) << ','
                << db_or_empty(t.volume_db) << '\n';
    }
    return;
  }
  nlohmann::json j;
  j["sediment"] = a.sediment.empty() ? nlohmann::json(nullptr) : nlohmann::json(core::find_sediment(a.sediment)->name);
  j["params"] = params_json(p);
  j["frequency_hz"] = f;
  j["sound_speed_mps"] = c;
  j["method"] = a.method;
  auto db_or_null = [](double v) { return v <= core::no_return_sb_db ? nlohmann::json(nullptr) : nlohmann::json(v); };
  nlohmann::json pts = nlohmann::json::array();
  for (const double g : angles) {
    const auto t = m.terms(g);
    const double sb = table ? table->sb_db(g) : t.sb_db;
    pts.push_back({{"grazing_deg", g},
                   {"has_return", sb > core::no_return_sb_db},
                   {"sb_db", db_or_null(sb)},
                   {"interface_db", db_or_null(t.interface_db)},
                   {"volume_db", db_or_null(t.volume_db)}});
  }
  j["points"] = pts;
  std::cout << j.dump(2) << "\n";
}

// ---------------------------------------------------------------- sediments

void run_sediments(const std::string& format) {
  auto aliases_of = [](const std::string& name) {
    std::string s;
    for (const auto& [alias, canonical] : core::sediment_aliases())
      if (canonical == name) s += (s.empty() ? "" : " ") + std::string(alias);
    return s;
  };
  if (format == "csv") {
    std::cout << "name,catalogue,aliases,mean_grain_size_phi,rho,nu,delta,sigma2,gamma,w2_cm4,source\n";
    for (const auto& s : core::sediment_catalogue()) {
      const auto& p = s.params;
      std::cout << s.name << ',' << s.catalogue << ',' << aliases_of(s.name) << ','
                << (s.mean_grain_size_phi ? fmt(*s.mean_grain_size_phi, 4) : "") << ',' << fmt(p.density_ratio, 6) << ','
                << fmt(p.sound_speed_ratio, 6) << ',' << fmt(p.loss_parameter, 8) << ',' << fmt(p.volume_parameter, 4)
                << ',' << fmt(p.spectral_exponent, 3) << ',' << fmt(p.spectral_strength_cm4, 9) << ",\"" << s.source
                << "\"\n";
    }
    return;
  }
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& s : core::sediment_catalogue()) {
    nlohmann::json j = {{"name", s.name}, {"catalogue", s.catalogue}, {"params", params_json(s.params)}, {"source", s.source}};
    j["mean_grain_size_phi"] = s.mean_grain_size_phi ? nlohmann::json(*s.mean_grain_size_phi) : nlohmann::json(nullptr);
    nlohmann::json al = nlohmann::json::array();
    for (const auto& [alias, canonical] : core::sediment_aliases())
      if (canonical == s.name) al.push_back(std::string(alias));
    j["aliases"] = al;
    arr.push_back(j);
  }
  std::cout << arr.dump(2) << "\n";
}

// ---------------------------------------------------------------- plot

struct PlotArgs {
  std::string frequency, svg, sound_speed = "1500", catalogue = "seed";
};

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '&') o += "&amp;";
    else if (ch == '<') o += "&lt;";
    else if (ch == '>') o += "&gt;";
    else o += ch;
  }
  return o;
}

void run_plot(const PlotArgs& a) {
  const std::string sub = "plot";
  const double f = require_number(sub, "--frequency-hz", a.frequency, "100 <= frequency_hz <= 1e7");
  const double c = require_number(sub, "--sound-speed-mps", a.sound_speed, "1000 <= sound_speed_mps <= 2000");
  std::vector<const core::Sediment*> seds;
  for (const auto& s : core::sediment_catalogue())
    if (s.catalogue == a.catalogue) seds.push_back(&s);
  if (seds.empty()) bad_argument(sub, "--catalogue: '" + a.catalogue + "' is not one of seed, apl, seed-table3");

  // Curves from 0.5 to 90 deg in 0.25 deg steps.
  std::vector<double> angles;
  for (int i = 2; i <= 360; ++i) angles.push_back(i * 0.25);
  std::vector<std::vector<double>> curves;
  double lo = 1e9, hi = -1e9;
  for (const auto* s : seds) {
    const core::JacksonModel m = require_model(sub, s->params, f, c);
    std::vector<double> v;
    for (double g : angles) {
      const double sb = m.sb_db(g);
      v.push_back(sb);
      if (g >= 2.0) lo = std::min(lo, sb);
      hi = std::max(hi, sb);
    }
    curves.push_back(std::move(v));
  }
  // Axis range: whole 10 dB steps, at most 80 dB tall (the lowest angles drop off the bottom).
  const double y_max = std::ceil(hi / 10.0) * 10.0;
  const double y_min = std::max(std::floor(lo / 10.0) * 10.0, y_max - 80.0);

  const double W = 900, H = 600, L = 80, R = 230, T = 50, B = 70;
  const double pw = W - L - R, ph = H - T - B;
  auto X = [&](double g) { return L + g / 90.0 * pw; };
  auto Y = [&](double db) { return T + (y_max - std::clamp(db, y_min, y_max)) / (y_max - y_min) * ph; };
  static const char* colours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                                  "#7f7f7f", "#bcbd22", "#17becf", "#393b79", "#637939", "#8c6d31", "#843c39"};
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << ' '
    << H << "\" font-family=\"sans-serif\" font-size=\"13\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o << "<text x=\"" << L + pw / 2 << "\" y=\"28\" text-anchor=\"middle\" font-size=\"16\">Seabed backscattering strength, Jackson/APL-UW, "
    << fmt(f / 1000.0, 1) << " kHz, c = " << fmt(c, 0) << " m/s (" << xml_escape(a.catalogue) << " catalogue)</text>\n";
  // Grid and ticks.
  for (int g = 0; g <= 90; g += 10) {
    o << "<line x1=\"" << X(g) << "\" y1=\"" << T << "\" x2=\"" << X(g) << "\" y2=\"" << T + ph
      << "\" stroke=\"#ddd\"/>\n<text x=\"" << X(g) << "\" y=\"" << T + ph + 18 << "\" text-anchor=\"middle\">" << g
      << "</text>\n";
  }
  for (double db = y_min; db <= y_max + 1e-9; db += 10.0) {
    o << "<line x1=\"" << L << "\" y1=\"" << Y(db) << "\" x2=\"" << L + pw << "\" y2=\"" << Y(db)
      << "\" stroke=\"#ddd\"/>\n<text x=\"" << L - 8 << "\" y=\"" << Y(db) + 4 << "\" text-anchor=\"end\">" << fmt(db, 0)
      << "</text>\n";
  }
  o << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"black\"/>\n";
  o << "<text x=\"" << L + pw / 2 << "\" y=\"" << H - 25 << "\" text-anchor=\"middle\">grazing angle (deg)</text>\n";
  o << "<text transform=\"translate(24," << T + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">S_b (dB)</text>\n";
  // Curves and legend.
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const char* col = colours[k % (sizeof colours / sizeof *colours)];
    o << "<polyline class=\"curve\" data-sediment=\"" << xml_escape(seds[k]->name) << "\" fill=\"none\" stroke=\"" << col
      << "\" stroke-width=\"1.8\" points=\"";
    for (std::size_t i = 0; i < angles.size(); ++i) o << fmt(X(angles[i]), 2) << ',' << fmt(Y(curves[k][i]), 2) << ' ';
    o << "\"/>\n";
    const double ly = T + 10 + 18.0 * static_cast<double>(k);
    o << "<line x1=\"" << L + pw + 15 << "\" y1=\"" << ly << "\" x2=\"" << L + pw + 40 << "\" y2=\"" << ly << "\" stroke=\""
      << col << "\" stroke-width=\"2.5\"/>\n<text x=\"" << L + pw + 46 << "\" y=\"" << ly + 4 << "\">"
      << xml_escape(seds[k]->name) << "</text>\n";
  }
  o << "</svg>\n";
  std::ofstream out(a.svg);
  if (!out) bad_argument(sub, "--svg: cannot write '" + a.svg + "'");
  out << o.str();
  if (!out.flush()) bad_argument(sub, "--svg: cannot write '" + a.svg + "'");
  std::cerr << "echotwin model plot: wrote " << curves.size() << " curves to " << a.svg << "\n";
}

const RegisterCommand reg([](CLI::App& root) {
  auto* model = root.add_subcommand("model", "Jackson/APL-UW seabed backscatter: evaluate, list sediments, plot");
  model->require_subcommand(1);
  {
    auto a = std::make_shared<BackscatterArgs>();
    auto* sub = model->add_subcommand("backscatter", "S_b against grazing angle for one sediment (CSV or JSON)");
    sub->add_option("--sediment", a->sediment, "Catalogue name or alias (see `echotwin model sediments`)");
    sub->add_option("--params", a->params, "rho=..,nu=..,delta=..,sigma2=..,gamma=..,w2_cm4=.. (all six)");
    sub->add_option("--frequency-hz", a->frequency, "Frequency (Hz), 100 ... 1e7 (the handbook covers 10-100 kHz)")->required();
    sub->add_option("--grazing-deg", a->grazing, "Angles (deg, 0-90): values and start:stop:step ranges, comma-separated")
        ->required();
    sub->add_option("--sound-speed-mps", a->sound_speed, "Water sound speed (m/s), 1000 ... 2000")->capture_default_str();
    sub->add_option("--method", a->method, "exact (closed forms per call) or table (tabulated, < 0.05 dB)")
        ->check(CLI::IsMember({"exact", "table"}))
        ->capture_default_str();
    sub->add_option("--format", a->format, "csv or json")->check(CLI::IsMember({"csv", "json"}))->capture_default_str();
    sub->callback([a] { run_backscatter(*a); });
  }
  {
    auto format = std::make_shared<std::string>("csv");
    auto* sub = model->add_subcommand("sediments", "The sediment catalogues (seed, apl, seed-table3) with every parameter");
    sub->add_option("--format", *format, "csv or json")->check(CLI::IsMember({"csv", "json"}))->capture_default_str();
    sub->callback([format] { run_sediments(*format); });
  }
  {
    auto a = std::make_shared<PlotArgs>();
    auto* sub = model->add_subcommand("plot", "S_b against grazing angle for a sediment catalogue, as SVG (seed Fig. 8)");
    sub->add_option("--frequency-hz", a->frequency, "Frequency (Hz), 100 ... 1e7")->required();
    sub->add_option("--svg", a->svg, "Output SVG file")->required();
    sub->add_option("--sound-speed-mps", a->sound_speed, "Water sound speed (m/s), 1000 ... 2000")->capture_default_str();
    sub->add_option("--catalogue", a->catalogue, "seed, apl or seed-table3")->capture_default_str();
    sub->callback([a] { run_plot(*a); });
  }
});

}  // namespace

}  // namespace echotwin::cli
