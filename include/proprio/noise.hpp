// proprio online side: noise of one estimator (MATH.md §4, §6): measurement noise R (ny x ny,
// optionally with the truncation term), process noise Q_z (2r x 2r) on Z = [xi'; xi], force
// random-walk intensity C_f (q x q). Sizes are template parameters, fixed by the types; values
// are set and validated (finite, symmetric, positive definite) at construction, never in a step.
// No exceptions: make() returns a Noise whose status() says whether it is usable.
#pragma once

#include <Eigen/Core>

#include "proprio/detail/dense.hpp"
#include "proprio/model.hpp"
#include "proprio/sensors.hpp"
#include "proprio/status.hpp"

namespace proprio {

template <int NY, int NZ, int NF>
class Noise {
 public:
  static constexpr int ny = NY, nz = NZ, nf = NF;
  using RMatrix = Mat<NY, NY>;
  using QzMatrix = Mat<NZ, NZ>;
  using CfMatrix = Mat<NF, NF>;

  Noise() = default;  ///< status() == not_initialized

  /// Validates and stores the three covariances (construction time; may allocate for Dynamic).
  static Noise make(const RMatrix& R, const QzMatrix& Qz, const CfMatrix& Cf) {
    Noise n;
    n.R_ = R;
    n.Qz_ = Qz;
    n.Cf_ = Cf;
    n.status_ = n.validate();
    return n;
  }

  /// Adds the truncation term of MATH.md §6 to R: the displacement block gets
  /// intensity * (H U_2) diag(sigma_2) (H U_2)^T and, when rates are present, the velocity block
  /// gets rate_intensity times the same matrix. HU2 is 6m x t (the next t balanced columns seen
  /// through H), sigma2 the matching t Hankel values. Re-validates; returns the new status.
  template <class HU2, class Sigma>
  Status add_truncation_term(const MeasurementLayout& layout, const Eigen::MatrixBase<HU2>& hu2,
                             const Eigen::MatrixBase<Sigma>& sigma2, double intensity,
                             double rate_intensity = 0.0) {
    const Eigen::Index nd = 6 * layout.imus;
    if (hu2.rows() != nd || sigma2.size() != hu2.cols() || R_.rows() != layout.rows()) {
      status_ = Status::size_mismatch;
      return status_;
    }
    if (!(intensity >= 0.0) || !(rate_intensity >= 0.0) || !sigma2.allFinite() ||
        (sigma2.array() < 0.0).any()) {
      status_ = Status::invalid_argument;
      return status_;
    }
    const Eigen::MatrixXd h = hu2;  // construction-time products at one (dynamic) size: dense.hpp
    const Eigen::MatrixXd term = detail::dense::product(h * Eigen::VectorXd(sigma2).asDiagonal(), h.transpose());
    R_.block(layout.displacement_row(0), layout.displacement_row(0), nd, nd) += intensity * term;
    if (layout.rates) R_.block(0, 0, nd, nd) += rate_intensity * term;
    status_ = validate();
    return status_;
  }

  /// Adds the measurement rows' model error, R += R_model (ny x ny, symmetric positive
  /// semidefinite): a generated sensor set's model_error_R() (what the reduced model misses at
  /// the sensors under the generator's force process, and the gyro bias, derived offline:
  /// docs/codegen.md, "Model error"). Re-validates; returns the new status.
  template <class Cov>
  Status add_model_error(const Eigen::MatrixBase<Cov>& r_model) {
    if (r_model.rows() != R_.rows() || r_model.cols() != R_.cols()) {
      status_ = Status::size_mismatch;
      return status_;
    }
    if (!r_model.allFinite()) {
      status_ = Status::invalid_argument;
      return status_;
    }
    R_ += r_model;
    status_ = validate();
    return status_;
  }

  Status status() const noexcept { return status_; }
  bool valid() const noexcept { return status_ == Status::ok; }
  const RMatrix& R() const noexcept { return R_; }
  const QzMatrix& Qz() const noexcept { return Qz_; }
  const CfMatrix& Cf() const noexcept { return Cf_; }

 private:
  Status validate() const {
    if (!detail::dense::is_spd(R_) || !detail::dense::is_spd(Qz_) || !detail::dense::is_spd(Cf_)) return Status::invalid_noise;
    return Status::ok;
  }

  RMatrix R_;
  QzMatrix Qz_;
  CfMatrix Cf_;
  Status status_ = Status::not_initialized;
};

/// The noise type an estimator over (Model, Sensors) expects.
template <class Model, class Sensors>
using NoiseFor = Noise<measurement_rows_v<Sensors>, 2 * Model::r, Model::q>;

using DynamicNoise = Noise<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>;

namespace detail {
template <class T>
struct is_noise : std::false_type {};
template <int A, int B, int C>
struct is_noise<Noise<A, B, C>> : std::true_type {};
}  // namespace detail

/// One readable static_assert per size problem of a noise type used with (Model, Sensors).
template <class M, class S, class N>
constexpr bool check_noise() {
  static_assert(detail::is_noise<N>::value, "proprio: the noise must be a proprio::Noise<ny, 2r, q> (see NoiseFor<Model, Sensors>)");
  if constexpr (detail::is_noise<N>::value) {
    static_assert(N::ny == measurement_rows_v<S>,
                  "proprio: noise of the wrong size: R must be ny x ny with ny = (rates ? 12 : 6) * imus (use NoiseFor<Model, Sensors>)");
    static_assert(N::nz == 2 * detail::r_of<M>(), "proprio: noise of the wrong size: Q_z must be 2r x 2r (use NoiseFor<Model, Sensors>)");
    static_assert(N::nf == detail::q_of<M>(), "proprio: noise of the wrong size: C_f must be q x q (use NoiseFor<Model, Sensors>)");
  }
  return true;
}

}  // namespace proprio
