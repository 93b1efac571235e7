#include "core/seabed/backscatter_table.hpp"

#include <bit>
#include <cmath>
#include <cstdint>

namespace echotwin::core {

namespace {
constexpr int mant_bits = 52;
constexpr int shift = mant_bits - BackscatterTable::nodes_per_octave_log2;
constexpr std::uint64_t nodes_per_octave = std::uint64_t{1} << BackscatterTable::nodes_per_octave_log2;
}  // namespace

double BackscatterTable::octave_node_deg(std::size_t idx) {
  const std::size_t e = idx / nodes_per_octave;
  const std::size_t j = idx % nodes_per_octave;
  return std::ldexp(1.0 + static_cast<double>(j) / static_cast<double>(nodes_per_octave),
                    static_cast<int>(e) - 10);
}

BackscatterTable::BackscatterTable(const JacksonModel& model)
    : model_(model), inv_step_(1.0 / uniform_step_deg) {
  const std::size_t n_oct = static_cast<std::size_t>(octaves) * nodes_per_octave + 1;
  octave_.resize(n_oct);
  for (std::size_t i = 0; i < n_oct; ++i) octave_[i] = static_cast<float>(model_.sb_db(octave_node_deg(i)));
  const std::size_t n_uni = static_cast<std::size_t>(std::lround((90.0 - split_deg) / uniform_step_deg)) + 1;
  uniform_.resize(n_uni);
  for (std::size_t i = 0; i < n_uni; ++i)
    uniform_[i] = static_cast<float>(model_.sb_db(split_deg + static_cast<double>(i) * uniform_step_deg));
}

double BackscatterTable::low_sb_db(double g) const {
  if (!(g >= lowest_deg)) {
    if (!(g > 0.0)) return no_return_sb_db;
    return model_.sb_db(g);  // below ~0.001 deg: rare, exact
  }
  // g * 2^10 lies in [1, 2^13): its exponent is the octave, its top mantissa bits the node.
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(g * 1024.0);
  const std::uint64_t e = (bits >> mant_bits) - 1023;
  const std::uint64_t mant = bits & ((std::uint64_t{1} << mant_bits) - 1);
  const std::size_t i = static_cast<std::size_t>(e * nodes_per_octave + (mant >> shift));
  const double f = static_cast<double>(mant & ((std::uint64_t{1} << shift) - 1)) * 0x1p-47;
  static_assert(shift == 47, "the fraction scale above assumes 32 nodes per octave");
  return octave_[i] + f * (octave_[i + 1] - octave_[i]);
}

std::vector<double> BackscatterTable::node_angles_deg() const {
  std::vector<double> out;
  out.reserve(size());
  for (std::size_t i = 0; i + 1 < octave_.size(); ++i) out.push_back(octave_node_deg(i));
  for (std::size_t i = 0; i < uniform_.size(); ++i) out.push_back(split_deg + static_cast<double>(i) * uniform_step_deg);
  return out;
}

}  // namespace echotwin::core
