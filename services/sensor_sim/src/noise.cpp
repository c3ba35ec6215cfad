#include "noise.hpp"

#include <cmath>

namespace apo::sensor_sim::detail {
namespace {

// Phi^-1(p) for p in (0, 1/2], by Newton's method on Phi(x) = erfc(-x / sqrt 2) / 2, started
// from the tail approximation x = -sqrt(-2 ln p) (which is below the root, where Newton's
// iteration on the convex left tail converges monotonically).
double normal_quantile_lower(double p) {
  constexpr double kSqrt2 = 1.4142135623730951;
  constexpr double kInvSqrt2Pi = 0.3989422804014327;
  double x = -std::sqrt(-2.0 * std::log(p));
  for (int i = 0; i < 60; ++i) {
    const double cdf = 0.5 * std::erfc(-x / kSqrt2);
    const double pdf = kInvSqrt2Pi * std::exp(-0.5 * x * x);
    const double step = (cdf - p) / pdf;
    x -= step;
    if (std::abs(step) < 1e-12) {
      break;
    }
  }
  return x;
}

std::array<float, 65536> make_table() {
  std::array<float, 65536> table{};
  constexpr int kHalf = 32768;
  for (int i = 0; i < kHalf; ++i) {
    const double p = (static_cast<double>(i) + 0.5) / 65536.0;
    const auto x = static_cast<float>(normal_quantile_lower(p));
    table[static_cast<std::size_t>(i)] = x;
    table[static_cast<std::size_t>(65535 - i)] = -x;
  }
  return table;
}

}  // namespace

const std::array<float, 65536>& normal_table() {
  static const std::array<float, 65536> table = make_table();
  return table;
}

}  // namespace apo::sensor_sim::detail
