// proprio online side, internal: helpers shared by the strategies (finite-input checks, row
// masks, the chi-square gate threshold). Not a public concept. The hot-path linear algebra is
// in kernels.hpp, the construction-time linear algebra in dense.hpp.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>

#include "proprio/detail/kernels.hpp"
#include "proprio/detail/measurement_layout.hpp"

namespace proprio::detail {

template <class F, std::size_t... I>
constexpr void visit_index_impl(std::size_t i, F& f, std::index_sequence<I...>) {
  (void)((i == I ? (f(std::integral_constant<std::size_t, I>{}), true) : false) || ...);
}
/// Calls f(std::integral_constant<size_t, i>) for a run-time i < N (a chain of compares, inlined).
template <std::size_t N, class F>
constexpr void visit_index(std::size_t i, F&& f) {
  visit_index_impl(i, f, std::make_index_sequence<N>{});
}


/// Every entry of v is finite: v - v is 0 for a finite entry and NaN for NaN or +-Inf, and the
/// NaN survives the sum (vectorized; Eigen's allFinite() tests entry by entry with a branch each).
template <class D>
EIGEN_ALWAYS_INLINE bool all_finite(const Eigen::MatrixBase<D>& v) noexcept {
  return (v.array() - v.array()).sum() == 0.0;
}

/// All rows of y that belong to unmasked IMUs are finite (masked rows may hold anything).
template <class D>
bool measurement_finite(const Eigen::MatrixBase<D>& y, const MeasurementLayout& lay, ImuMask mask) noexcept {
  if (!mask.any()) return all_finite(y);
  for (int i = 0; i < lay.imus; ++i) {
    if (mask.is_missing(i)) continue;
    if (!all_finite(y.template segment<6>(lay.displacement_row(i)))) return false;
    if (lay.rates && !all_finite(y.template segment<6>(lay.velocity_row(i)))) return false;
  }
  return true;
}

/// Number of measurement rows left by the mask.
inline int active_rows(const MeasurementLayout& lay, ImuMask mask) noexcept {
  int n = 0;
  for (int i = 0; i < lay.imus; ++i)
    if (!mask.is_missing(i)) n += lay.rates ? 12 : 6;
  return n;
}

/// Mask bits above the number of IMUs are ignored; a mask naming every IMU means predict-only.
inline ImuMask clamp_mask(ImuMask mask, int imus) noexcept {
  const std::uint32_t all = imus >= 32 ? 0xffffffffu : ((1u << imus) - 1u);
  return ImuMask{mask.missing & all};
}

/// Regularized lower incomplete gamma P(a, x) by its power series (converges for all x > 0;
/// construction-time only, used for chi-square quantiles).
inline double regularized_gamma_p(double a, double x) {
  if (x <= 0.0) return 0.0;
  double term = 1.0 / a, sum = term;
  for (int n = 1; n < 100000; ++n) {
    term *= x / (a + n);
    sum += term;
    if (term < sum * 1e-17) break;
  }
  return std::exp(std::log(sum) - x + a * std::log(x) - std::lgamma(a));
}

/// Quantile of the chi-square distribution with `dof` degrees of freedom at `probability`
/// (bisection on the CDF). Returns +inf for probability >= 1 (gate disabled).
inline double chi_square_quantile(int dof, double probability) {
  if (!(probability < 1.0)) return std::numeric_limits<double>::infinity();
  if (dof <= 0 || !(probability > 0.0)) return 0.0;
  const double a = 0.5 * dof;
  double lo = 0.0, hi = dof + 10.0;
  while (regularized_gamma_p(a, 0.5 * hi) < probability) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (regularized_gamma_p(a, 0.5 * mid) < probability ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// log(2 pi)
inline constexpr double log_two_pi = 1.8378770664093454835606594728112;

}  // namespace proprio::detail
