// proprio online side: the sensor-set concept (IMUs bound to one reduced model, MATH.md §6),
// the per-IMU measurement record, the IMU mask and the measurement-vector layout (3.12).
//
// A sensor-set type is a plain struct (hand-written or generated):
//   using model = SomeModel;                 // the model (contact case) it was built for
//   static constexpr int imus;               // m, 1..32
//   static constexpr bool rates;             // true: gyro-rate rows (relative velocities) present
//   static constexpr bool observable;        // generator's verdict: rank(H U_1) == r (MATH.md §7)
//   static constexpr int pressures;          // pressure inputs, must equal model::p
//   static M HU1();                          // Eigen::Matrix<double, 6*imus, model::r>
//   static M static_response();              // optional, Eigen::Matrix<double, 6*imus, model::q>:
//                                            // H K^-1 A_e, the full model's static response at the
//                                            // sensors (displacement rows, MATH.md §5); generated
//                                            // sets have it. Without it the reduced model's
//                                            // H U_1 Kr^-1 Brf stands in (reduced_static_response()).
// Measurement vector y (MATH.md (3.12)), ny = (rates ? 12 : 6) * imus rows:
//   rates:    y = [v_0 .. v_{m-1} ; d_0 .. d_{m-1}]   (6 rows each: relative velocities, then
//                                                     relative displacements)
//   no rates: y = [d_0 .. d_{m-1}]
// with d_i = [u_i - u_j; u_j - u_k] of IMU i's plate nodes (MATH.md (4.2)) and v_i its rate.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "proprio/detail/dense.hpp"
#include "proprio/detail/measurement_layout.hpp"
#include "proprio/model.hpp"

namespace proprio {

/// Relative measurements of one IMU plate (MATH.md (4.2)): displacement = [u_i-u_j; u_j-u_k],
/// velocity = its time derivative (from the gyro). valid = false masks the IMU.
struct ImuMeasurement {
  Eigen::Matrix<double, 6, 1> displacement = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> velocity = Eigen::Matrix<double, 6, 1>::Zero();
  bool valid = true;
};

namespace detail {

template <class T, class = void>
struct has_model_type : std::false_type {};
template <class T>
struct has_model_type<T, std::void_t<typename T::model>> : std::true_type {};

#define PROPRIO_DETAIL_HAS_CONST(member, kind)                                                  \
  template <class T, class = void>                                                              \
  struct has_##member : std::false_type {};                                                     \
  template <class T>                                                                            \
  struct has_##member<T, std::void_t<decltype(T::member)>>                                      \
      : std::is_same<std::remove_cv_t<decltype(T::member)>, kind> {};
PROPRIO_DETAIL_HAS_CONST(imus, int)
PROPRIO_DETAIL_HAS_CONST(rates, bool)
PROPRIO_DETAIL_HAS_CONST(observable, bool)
PROPRIO_DETAIL_HAS_CONST(pressures, int)
#undef PROPRIO_DETAIL_HAS_CONST

template <class S>
constexpr int imus_of() {
  if constexpr (has_imus<S>::value) return S::imus; else return 1;
}
template <class S>
constexpr bool rates_of() {
  if constexpr (has_rates<S>::value) return S::rates; else return false;
}
template <class S>
constexpr bool observable_of() {
  if constexpr (has_observable<S>::value) return S::observable; else return true;
}
template <class S>
constexpr int pressures_of() {
  if constexpr (has_pressures<S>::value) return S::pressures; else return -1;
}
template <class T, class = void>
struct has_static_response : std::false_type {};
template <class T>
struct has_static_response<T, std::void_t<decltype(T::static_response())>> : std::true_type {};
template <class S, class M>
constexpr bool same_model() {
  if constexpr (has_model_type<S>::value) return std::is_same_v<typename S::model, M>; else return false;
}

}  // namespace detail

/// Rows of the measurement vector of a sensor-set type.
template <class S>
inline constexpr int measurement_rows_v = (detail::rates_of<S>() ? 12 : 6) * detail::imus_of<S>();

/// One readable static_assert per problem of a sensor set used with model M.
template <class M, class S>
constexpr bool check_sensors() {
  using namespace detail;
  static_assert(check_model<M>(), "proprio: invalid model type");
  static_assert(has_model_type<S>::value, "proprio: the sensor set must declare `using model = <its model type>;`");
  static_assert(same_model<S, M>(), "proprio: this sensor set was made for another model (Sensors::model is not the estimator's Model)");
  static_assert(has_imus<S>::value && imus_of<S>() >= 1 && imus_of<S>() <= 32,
                "proprio: the sensor set must declare `static constexpr int imus` in 1..32");
  static_assert(has_rates<S>::value, "proprio: the sensor set must declare `static constexpr bool rates` (gyro-rate rows present)");
  static_assert(has_observable<S>::value, "proprio: the sensor set must declare `static constexpr bool observable` (MATH.md §7)");
  static_assert(observable_of<S>(),
                "proprio: this sensor set is marked unobservable by the generator (MATH.md §7: H U_1 lacks full column rank r); add IMUs or re-run `proprio place`");
  static_assert(has_pressures<S>::value, "proprio: the sensor set must declare `static constexpr int pressures`");
  static_assert(pressures_of<S>() == p_of<M>(),
                "proprio: size mismatch: the sensor set's pressure inputs (Sensors::pressures) differ from the model's chambers (Model::p)");
  static_assert(HU1_is<S, 6 * imus_of<S>(), r_of<M>()>::value,
                "proprio: size mismatch: Sensors::HU1() must return Eigen::Matrix<double, 6*imus, Model::r> (MATH.md §6)");
  static_assert(!has_static_response<S>::value || static_response_is<S, 6 * imus_of<S>(), q_of<M>()>::value,
                "proprio: size mismatch: Sensors::static_response() must return Eigen::Matrix<double, 6*imus, Model::q> (H K^-1 A_e, MATH.md §5)");
  return true;
}

/// The reduced model's static response at the sensors, H U_1 Kr^-1 Brf (6m x q): the stand-in
/// for a sensor set that does not give the full model's H K^-1 A_e. The Galerkin projection on
/// U_1 does not keep the static response exactly (on the built-in bar 0.7-20 % off per case,
/// docs/demo.md), so generated sensor sets emit the full one. Construction only (an r x r
/// Cholesky solve, detail/dense.hpp); all NaN when Kr is not positive definite.
template <class DH, class DK, class DB>
Eigen::Matrix<double, DH::RowsAtCompileTime, DB::ColsAtCompileTime> reduced_static_response(
    const Eigen::MatrixBase<DH>& HU1, const Eigen::MatrixBase<DK>& Kr, const Eigen::MatrixBase<DB>& Brf) {
  Eigen::MatrixXd x = Brf;
  if (!detail::dense::spd_solve(Kr, x)) x.setConstant(std::numeric_limits<double>::quiet_NaN());
  return detail::dense::product(HU1, x);
}

/// H U_1, the static response at the sensors and the layout of one sensor set, copied at
/// construction (fixed or Eigen::Dynamic).
template <int R, int ND, int Q>
struct SensorData {
  Mat<ND, R> HU1;  ///< 6m x r: displacement block of (3.12); the velocity block is the same matrix
  /// 6m x q: static response of the displacement rows to the contact force (H K^-1 A_e), used by
  /// the quasi-static identification score (static_least_squares.hpp). Dynamic sizes: may be
  /// left empty, then reduced_static_response() stands in.
  Mat<ND, Q> static_response;
  int imus = 0;
  bool rates = false;
  MeasurementLayout layout() const noexcept { return MeasurementLayout{imus, rates}; }
  int rows() const noexcept { return layout().rows(); }
  Status validate(int r) const noexcept {
    if (imus < 1 || imus > 32 || HU1.rows() != 6 * imus || HU1.cols() != r) return Status::size_mismatch;
    if (static_response.size() != 0 && static_response.rows() != 6 * imus) return Status::size_mismatch;
    return HU1.allFinite() && static_response.allFinite() ? Status::ok : Status::invalid_argument;
  }
};

using DynamicSensors = SensorData<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>;

template <class S>
using SensorDataOf = SensorData<S::model::r, 6 * S::imus, S::model::q>;

template <class S>
SensorDataOf<S> sensor_data() {
  SensorDataOf<S> d;
  d.HU1 = S::HU1();
  if constexpr (detail::has_static_response<S>::value) d.static_response = S::static_response();
  else d.static_response = reduced_static_response(d.HU1, S::model::Kr(), S::model::Brf());
  d.imus = S::imus;
  d.rates = S::rates;
  return d;
}

template <int R, int ND, int Q>
DynamicSensors to_dynamic(const SensorData<R, ND, Q>& s) {
  DynamicSensors d;
  d.HU1 = s.HU1;
  d.static_response = s.static_response;
  d.imus = s.imus;
  d.rates = s.rates;
  return d;
}

/// Packs per-IMU measurements into y (layout above); an invalid IMU sets its mask bit and zeros
/// its rows. No allocation.
template <int NY, std::size_t M>
ImuMask pack_measurements(const std::array<ImuMeasurement, M>& imus, bool rates,
                          Eigen::Matrix<double, NY, 1>& y) noexcept {
  const MeasurementLayout lay{static_cast<int>(M), rates};
  ImuMask mask;
  for (int i = 0; i < static_cast<int>(M); ++i) {
    const ImuMeasurement& s = imus[static_cast<std::size_t>(i)];
    const bool ok = s.valid;
    if (!ok) mask = mask.with_missing(i);
    y.template segment<6>(lay.displacement_row(i)) = ok ? s.displacement : Eigen::Matrix<double, 6, 1>::Zero();
    if (rates) y.template segment<6>(lay.velocity_row(i)) = ok ? s.velocity : Eigen::Matrix<double, 6, 1>::Zero();
  }
  return mask;
}

}  // namespace proprio
