// proprio online side: MovingContactEstimator, the contact that moves between the contact cases
// of one robot, its force, the shape, and which case it is in, found from the data (docs/math.md
// §8b; beyond the thesis, which switches on a known schedule, MATH.md §8).
//
// Superposition instead of state transfer. The FEM is linear, so the sensors see the sum of every
// contact case's reduced response to the force on its own segment. When the contact moves from
// case a to case b, a's reduced state keeps evolving with no force (a "remnant", under A1_a) and
// b's starts at zero with the force carried over: no T_ji transfer, so none of its representation
// error. The measurement model of case j with augmented state X_j = [xi'; xi; f] (2r + q) is
//   y = H_j X_j + sum_k Hz_k zeta_k + e,  H_j = [[H U_1, 0, 0], [0, H U_1, D_j]]   (no rates: the
//   second block row only), Hz_k = H_k's first 2r_k columns, zeta_k the remnants,
//   D_j = Psi_j - H U_1 Kr^-1 Brf  (the full model's static response at the sensors, the sensor
//   set's static_response(), minus the reduced one: the reduced static response is 0.7-20 % off
//   on the built-in bar, more than the cases differ; D_j = 0 without static_response()).
//
// The detector (a generalized likelihood ratio over the change time and the new case):
//   - an active Kalman filter on the active case's X, with the remnants subtracted;
//   - every `spawn_every` samples, for every other case b, a challenger "the contact moved to b
//     now": its own Kalman filter on X_b = [0; 0; f carried] with the old active state as a
//     further remnant of its own; its lead is the sum of its innovation log-likelihood minus the
//     active filter's since it was spawned;
//   - a challenger is dropped when its lead falls below drop_lead, or when it is older than
//     `window` samples and not its case's best;
//   - when a lead passes `threshold`, the detector waits `delay` samples (the evidence of a
//     later, better change time and of the other cases accumulates), then switches to the best
//     challenger as soon as its case leads every other case (and the active one) by `margin`, or
//     after `max_wait` more samples. The old active state joins the remnants; all challengers
//     are dropped (they were hypotheses against the old active case).
// Each filter is a Kalman filter in information form: P+ = (P-^-1 + J)^-1, J = H^T R^-1 H and
// G = H^T R^-1 precomputed, X+ = X- + P+ (G y' - J X-) (K = P+ H^T R^-1); the log-likelihood of the
// innovation nu = y' - H X- (S = H P- H^T + R) from the same factors:
//   nu^T S^-1 nu = nu^T R^-1 nu - b^T P+ b,  b = H^T R^-1 nu           (Woodbury)
//   log det S    = log det R + log det P- + log det(P-^-1 + J)
// (the constant -ny/2 log 2 pi is left out: every filter has the same ny). No rank condition on H
// (unlike a compressed measurement), and the cost per filter is a few (2r+q)^3, not ny^3.
//
// Memory: everything is a member of fixed size (cases x Slots challengers, each with its own
// (2r+q)^2 covariance); construct it once (static storage or the heap at start-up). A step does
// not allocate, lock or throw. Limits: no pressure chambers (their response would have to be
// carried across a switch as well; static_assert); a masked IMU makes the step predict-only.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <tuple>
#include <type_traits>
#include <utility>

#include "proprio/detail/common.hpp"
#include "proprio/detail/compressed_measurement.hpp"
#include "proprio/detail/dense.hpp"
#include "proprio/detail/kernels.hpp"
#include "proprio/model.hpp"
#include "proprio/noise.hpp"
#include "proprio/sensors.hpp"
#include "proprio/status.hpp"

namespace proprio {

struct MovingContactOptions {
  std::size_t initial_case = 0;  ///< the case the contact starts in
  int spawn_every = 20;          ///< samples between challenger spawns (one per other case)
  int window = 20;               ///< samples a challenger lives unless it leads its case
  double threshold = 30.0;       ///< lead (log-likelihood) that starts a decision
  int delay = 30;                ///< samples waited after the threshold before deciding
  double margin = 20.0;          ///< lead the chosen case needs over every other case
  int max_wait = 50;             ///< samples after `delay` to switch to the best case anyway
  double drop_lead = -100.0;     ///< a challenger below this lead is dropped
  /// sigma (N) of the force change a move may bring, added to the carried force's covariance at
  /// a spawn; required (> 0): the size of the contact forces the application expects
  double challenger_force_sigma = 0.0;
  double initial_state_variance = 1e-12;  ///< P0 on [xi'; xi] (reduced coordinates), also at a spawn
  /// P0 on f (N^2) of the first active filter, and the prior of the first sample's force fit
  double initial_force_variance = 1.0;
  /// The first sample sets the state to the static equilibrium of the force fit to the
  /// displacement rows (the full static response Psi of the initial case, with the prior
  /// N(0, initial_force_variance I): a direction the IMUs barely see stays near 0): a robot at
  /// rest under a load at start-up. Otherwise the state starts at zero.
  bool initialize_from_first_sample = true;
};

namespace detail {

template <class C, class = void>
struct has_case_lists : std::false_type {};
template <class C>
struct has_case_lists<C, std::void_t<decltype(std::tuple_size<typename C::models>::value),
                                     decltype(std::tuple_size<typename C::sensors>::value)>> : std::true_type {};

template <class M, class = void>
struct has_force_basis : std::false_type {};
template <class M>
struct has_force_basis<M, std::void_t<decltype(M::force_basis())>>
    : std::is_same<std::decay_t<decltype(M::force_basis())>, Mat<3, M::q>> {};

/// Columns of the contact force's x, y, z for the model's q force coordinates (MATH.md §7).
template <class M>
Mat<3, M::q> force_basis_of() {
  if constexpr (has_force_basis<M>::value) return M::force_basis();
  else return Mat<3, M::q>::Identity();
}

template <class Models, class Sensors, std::size_t... I>
constexpr bool case_lists_match(std::index_sequence<I...>) {
  return (std::is_same_v<typename std::tuple_element_t<I, Sensors>::model, std::tuple_element_t<I, Models>> && ...);
}

template <class Models, std::size_t... I>
constexpr int max_state(std::index_sequence<I...>) {
  int m = 0;
  ((m = std::max(m, 2 * std::tuple_element_t<I, Models>::r)), ...);
  return m;
}

/// The construction of one contact case's constant matrices (MovingCase::build()), at dynamic
/// sizes (detail/dense.hpp: one instantiation for every case and shape). Psi may be empty (the
/// reduced static response stands in, D = 0). False if Kr, R, R's displacement block or the
/// force fit's normal matrix is not positive definite, or a result is not finite.
struct MovingCaseMatrices {
  Eigen::MatrixXd F, Q, H, G, J, Rinv, ls_force, static_xi;
  double logdet_R = 0.0;

  template <int = 0>
  bool build(const Eigen::MatrixXd& A1, const Eigen::MatrixXd& Af, const Eigen::MatrixXd& Kr, const Eigen::MatrixXd& Brf,
             const Eigen::MatrixXd& HU1, const Eigen::MatrixXd& Psi_full, bool rates, const Eigen::MatrixXd& R,
             const Eigen::MatrixXd& Qz, const Eigen::MatrixXd& Cf, double force_prior_variance) {
    using Eigen::MatrixXd;
    const Eigen::Index r = Kr.rows(), q = Brf.cols(), nz = 2 * r, n = nz + q, nd = HU1.rows(), ny = R.rows();
    static_xi = Brf;
    if (!dense::spd_solve(Kr, static_xi)) return false;
    const MatrixXd Psi = Psi_full.size() != 0 ? Psi_full : dense::product(HU1, static_xi);
    F = augmented_transition(A1, Af);
    Q = augmented_process_noise(Qz, Cf);
    H.setZero(ny, n);
    if (rates) H.topLeftCorner(nd, r) = HU1;
    H.block(ny - nd, r, nd, r) = HU1;
    H.block(ny - nd, nz, nd, q) = Psi - dense::product(HU1, static_xi);  // D_j
    MatrixXd Lr;
    if (!dense::cholesky(R, Lr)) return false;
    Rinv = MatrixXd::Identity(ny, ny);
    dense::cholesky_solve_in_place(Lr, Rinv);
    logdet_R = dense::log_det_from_cholesky(Lr);
    G = dense::product(H.transpose(), Rinv);
    const MatrixXd J0 = dense::product(G, H);
    J = 0.5 * (J0 + J0.transpose());
    MatrixXd RdPsi = Psi;
    if (!dense::spd_solve(R.bottomRightCorner(nd, nd), RdPsi)) return false;
    ls_force = RdPsi.transpose();
    if (!dense::spd_solve(dense::product(Psi.transpose(), RdPsi) + MatrixXd::Identity(q, q) / force_prior_variance, ls_force))
      return false;
    return Q.allFinite() && F.allFinite() && G.allFinite() && J.allFinite() && ls_force.allFinite() && std::isfinite(logdet_R);
  }
};

/// The constant matrices of one contact case (construction time) and its filter's step, keyed on
/// the case's shape (reduced order R, force components Q, measurement rows NY, of them ND
/// displacement rows, NO3 output rows): cases of the same shape share one instantiation.
template <int R, int Q_, int NY, int ND, int NO3>
struct MovingCase {
  static constexpr int r = R, q = Q_, nz = 2 * r, n = nz + q, ny = NY, nd = ND;
  static constexpr int no3 = NO3;
  using X = Vec<n>;
  using P = Mat<n, n>;

  Mat<n, n> F, Q;            // [[A1, Af], [0, I]], blkdiag(Q_z, C_f)
  auto A1() const noexcept { return F.template topLeftCorner<nz, nz>(); }  // a remnant's transition
  Mat<ny, n> H;              // [[H U_1, 0, 0], [0, H U_1, D]]
  Mat<n, ny> G;              // H^T R^-1
  Mat<n, n> J;               // H^T R^-1 H
  Mat<ny, ny> Rinv;
  double logdet_R = 0.0;
  Mat<q, nd> ls_force;       // (Psi^T Rd^-1 Psi + I / s0^2)^-1 Psi^T Rd^-1: the force of y_d, prior N(0, s0^2 I)
  Mat<r, q> static_xi;       // Kr^-1 Brf
  Mat<no3, r> U1_out;
  Mat<3, q> basis;           // force coordinates -> contact x, y, z

  /// Construction: the matrices of MovingCaseMatrices::build(), the output rows of U_1 and the
  /// force basis, copied into the fixed-size members.
  void assign(const MovingCaseMatrices& m, const Eigen::MatrixXd& U1_out_rows, const Eigen::MatrixXd& force_basis) {
    F = m.F; Q = m.Q; H = m.H; G = m.G; J = m.J; Rinv = m.Rinv; logdet_R = m.logdet_R;
    ls_force = m.ls_force; static_xi = m.static_xi;
    U1_out = U1_out_rows;
    basis = force_basis;
  }

  /// One Kalman step in information form on the remnant-free measurement y1 (header comment).
  /// Writes the posterior into (x, p), the innovation log-likelihood into ll and the normalized
  /// innovation squared nu^T S^-1 nu into nis; false (x, p untouched) if a factorization fails. ws: the caller's workspace (members, no temporaries
  /// on the heap).
  struct Workspace {
    X xm, b, jx, dx;
    P pm, info, pp;
    Vec<ny> ry;
    Eigen::LLT<P> llt_pm, llt_info;
  };
  bool step(X& x, P& p, const Vec<ny>& y1, double& ll, double& nis, Workspace& ws) const noexcept {
    predict_into(x, p, ws);
    ws.llt_pm.compute(ws.pm);
    if (ws.llt_pm.info() != Eigen::Success) return false;
    ws.info.setIdentity();
    ws.llt_pm.solveInPlace(ws.info);  // P-^-1
    ws.info += J;
    ws.llt_info.compute(ws.info);
    if (ws.llt_info.info() != Eigen::Success) return false;
    ws.pp.setIdentity();
    ws.llt_info.solveInPlace(ws.pp);  // P+
    mirror_lower(ws.pp);
    // b = H^T R^-1 nu = G y1 - J x-;  nu^T R^-1 nu = y1^T R^-1 y1 - 2 x-^T G y1 + x-^T J x-
    ws.ry.noalias() = Rinv * y1;
    ws.b.noalias() = G * y1;
    const double yRy = y1.dot(ws.ry), xGy = ws.xm.dot(ws.b);
    ws.jx.noalias() = J * ws.xm;
    const double nuRnu = yRy - 2.0 * xGy + ws.xm.dot(ws.jx);
    ws.b -= ws.jx;
    ws.dx.noalias() = ws.pp * ws.b;
    const double quad = nuRnu - ws.b.dot(ws.dx);
    const double logdet_pm = 2.0 * ws.llt_pm.matrixLLT().diagonal().array().log().sum();
    const double logdet_info = 2.0 * ws.llt_info.matrixLLT().diagonal().array().log().sum();
    const double l = -0.5 * (quad + logdet_R + logdet_pm + logdet_info);
    if (!std::isfinite(l)) return false;
    x = ws.xm + ws.dx;
    p = ws.pp;
    ll = l;
    nis = quad;
    return true;
  }
  /// Prediction only (a masked sample).
  void predict(X& x, P& p, Workspace& ws) const noexcept {
    predict_into(x, p, ws);
    x = ws.xm;
    p = ws.pm;
  }
  /// ws.xm = F x, ws.pm = F p F^T + Q (exactly symmetric); x and p are left as they are.
  void predict_into(const X& x, const P& p, Workspace& ws) const noexcept {
    ws.xm.noalias() = F * x;
    ws.pp.noalias() = F * p;
    ws.pm.noalias() = ws.pp * F.transpose();
    ws.pm += Q;
    mirror_lower(ws.pm);
  }
};

}  // namespace detail

/// Cases: `using models = std::tuple<Case0, ...>; using sensors = std::tuple<Case0_sensors, ...>;`
/// (the generated `robots::<robot>::cases`). Slots: challengers held per case (at least
/// ceil(window / spawn_every) + 1: with the defaults, the youngest and the case's best).
template <class Cases, int Slots = 2>
class MovingContactEstimator {
  static_assert(detail::has_case_lists<Cases>::value,
                "proprio: MovingContactEstimator needs a cases type with `using models = std::tuple<...>;` and "
                "`using sensors = std::tuple<...>;` (one sensor set per contact case, as robots::<robot>::cases)");
  using Models = typename Cases::models;
  using SensorSets = typename Cases::sensors;
  static constexpr std::size_t N = std::tuple_size_v<Models>;
  static_assert(N >= 2, "proprio: MovingContactEstimator needs at least two contact cases");
  static_assert(std::tuple_size_v<SensorSets> == N, "proprio: Cases::sensors must hold one sensor set per model of Cases::models");
  static_assert(detail::case_lists_match<Models, SensorSets>(std::make_index_sequence<N>{}),
                "proprio: Cases::sensors element I must be the sensor set of Cases::models element I (Sensors::model)");
  static_assert(Slots >= 2, "proprio: MovingContactEstimator needs at least 2 challenger slots per case");

  template <std::size_t I>
  using Model = std::tuple_element_t<I, Models>;
  template <std::size_t I>
  using Sens = std::tuple_element_t<I, SensorSets>;
  template <std::size_t... I>
  static constexpr bool all_valid(std::index_sequence<I...>) {
    return (check_sensors<Model<I>, Sens<I>>() && ...);
  }
  static_assert(all_valid(std::make_index_sequence<N>{}), "proprio: invalid model or sensor set in Cases");
  template <std::size_t... I>
  static constexpr bool same_rows(std::index_sequence<I...>) {
    return ((measurement_rows_v<Sens<I>> == measurement_rows_v<Sens<0>>) && ...);
  }
  static_assert(same_rows(std::make_index_sequence<N>{}), "proprio: all contact cases must share the same IMUs (same measurement rows)");
  template <std::size_t... I>
  static constexpr bool no_chambers(std::index_sequence<I...>) {
    return ((Model<I>::p == 0) && ...);
  }
  static_assert(no_chambers(std::make_index_sequence<N>{}),
                "proprio: MovingContactEstimator does not support pressure chambers yet (Model::p must be 0): their "
                "response would have to be carried across a change of contact case");
  template <std::size_t... I>
  static constexpr bool same_outputs(std::index_sequence<I...>) {
    return ((Model<I>::outputs == Model<0>::outputs) && ...);
  }
  static_assert(same_outputs(std::make_index_sequence<N>{}), "proprio: all contact cases must share the output nodes");

 public:
  static constexpr std::size_t cases = N;
  static constexpr int ny = measurement_rows_v<Sens<0>>;
  static constexpr int outputs = Model<0>::outputs;
  static constexpr int slots = Slots;
  using Measurement = Vec<ny>;

 private:
  template <class Seq>
  struct noise_tuple;
  template <std::size_t... I>
  struct noise_tuple<std::index_sequence<I...>> {
    using type = std::tuple<NoiseFor<Model<I>, Sens<I>>...>;
    using consts = std::tuple<detail::MovingCase<Model<I>::r, Model<I>::q, measurement_rows_v<Sens<I>>, 6 * Sens<I>::imus,
                                                 3 * Model<I>::outputs>...>;
  };
  using Seq = std::make_index_sequence<N>;
  static constexpr int ZMAX = detail::max_state<Models>(Seq{});

  template <std::size_t I>
  using Const = std::tuple_element_t<I, typename noise_tuple<Seq>::consts>;
  template <std::size_t I>
  struct Filter {
    typename Const<I>::X x;
    typename Const<I>::P p;
  };
  struct Challenger {
    double lead = 0.0;
    int age = 0;
    bool alive = false;
  };
  template <std::size_t I>
  struct CaseState {
    Filter<I> active;                               // used while I is the active case
    std::array<Filter<I>, Slots> challenger;        // "moved to I at the spawn"
    Vec<2 * Model<I>::r> remnant = Vec<2 * Model<I>::r>::Zero();
    typename Const<I>::Workspace ws;
  };
  template <class S>
  struct state_tuple;
  template <std::size_t... I>
  struct state_tuple<std::index_sequence<I...>> {
    using type = std::tuple<CaseState<I>...>;
  };

 public:
  using NoiseTuple = typename noise_tuple<Seq>::type;

  MovingContactEstimator(const NoiseTuple& noises, const MovingContactOptions& options) : opt_(options) {
    status_ = Status::ok;
    bool ok = true;
    build_all(noises, ok, Seq{});
    if (!ok) status_ = Status::invalid_noise;
    const int needed = (options.spawn_every > 0 ? (options.window + options.spawn_every - 1) / options.spawn_every : 0) + 1;
    if (options.initial_case >= N || options.spawn_every < 1 || options.window < 1 || needed > Slots ||
        !(options.threshold > 0.0) || options.delay < 0 || !(options.margin >= 0.0) || options.max_wait < 0 ||
        !(options.drop_lead < 0.0) || !(options.challenger_force_sigma > 0.0) ||
        !(options.initial_state_variance > 0.0) || !(options.initial_force_variance > 0.0) ||
        !std::isfinite(options.challenger_force_sigma))
      status_ = Status::invalid_argument;
    active_ = options.initial_case < N ? options.initial_case : 0;
    reset();
  }

  Status status() const noexcept { return status_; }
  std::size_t active_case() const noexcept { return active_; }
  std::uint64_t switches() const noexcept { return switches_; }
  std::uint64_t samples() const noexcept { return samples_; }
  /// Every case's best challenger lead over the active filter (-infinity: none alive; the active
  /// case's is 0).
  const std::array<double, N>& leads() const noexcept { return best_lead_; }
  /// The active filter's last innovation log-likelihood (without the -ny/2 log 2 pi constant).
  double last_log_likelihood() const noexcept { return ll_active_; }
  /// The active filter's last normalized innovation squared nu^T S^-1 nu over all ny rows
  /// (MATH.md §11: chi-square with ny degrees of freedom for a consistent filter).
  double last_nis() const noexcept { return nis_active_; }
  /// Contact force of the active case in contact x, y, z (force_basis() of the case).
  const Eigen::Vector3d& force() const noexcept { return force_; }
  /// Output-node displacements: the active state plus every remnant (superposition).
  const Vec<3 * outputs>& node_displacements() const noexcept { return shape_; }

  /// Restart on `initial_case` with the initial covariance; the next sample initializes again.
  void reset() noexcept {
    initialized_ = false;
    pending_ = false;
    waited_ = 0;
    samples_ = 0;
    switches_ = 0;
    ll_active_ = 0.0;
    nis_active_ = 0.0;
    force_.setZero();
    shape_.setZero();
    active_ = opt_.initial_case < N ? opt_.initial_case : 0;
    best_lead_.fill(-std::numeric_limits<double>::infinity());
    for (auto& row : ch_)
      for (auto& c : row) c = Challenger{};
    for_each_case([&](auto I, auto& s) {
      (void)I;
      s.remnant.setZero();
      s.active.x.setZero();
      s.active.p = initial_covariance<decltype(I)::value>(opt_.initial_force_variance);
    });
  }

  /// One sample. Status::ok (updated), predict_only (an IMU masked: every filter predicted, no
  /// evidence counted), rejected_nan (state unchanged), numerical_failure (the active filter's
  /// factorization failed: it kept its state; the remnants advanced, as time did), not_initialized.
  Status step(const Measurement& y, ImuMask mask = ImuMask{}) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    if (!detail::measurement_finite(y, MeasurementLayout{Sens<0>::imus, Sens<0>::rates}, mask)) return Status::rejected_nan;
    if (!initialized_) {
      if (opt_.initialize_from_first_sample && !mask.any()) start_from(y);
      initialized_ = true;
    }
    // 1. the remnants evolve freely; their sum seen at the sensors
    y_rem_.setZero();
    for_each_case([&](auto I, auto& s) {
      constexpr std::size_t i = decltype(I)::value;
      const Const<i>& c = std::get<i>(consts_);
      tmp_z_<i>().noalias() = c.A1() * s.remnant;
      s.remnant = tmp_z_<i>();
      // a decayed remnant is flushed to zero before it reaches subnormal numbers, whose arithmetic
      // is many times slower (after about 40 min on the bar's slowest mode)
      if (!(s.remnant.squaredNorm() > 1e-200)) s.remnant.setZero();
      y_rem_.noalias() += c.H.template leftCols<Const<i>::nz>() * s.remnant;
    });
    // 2. the challengers' own remnant (the active state at their spawn), in the active case's space
    detail::visit_index<N>(active_, [&](auto A) {
      constexpr std::size_t a = decltype(A)::value;
      const Const<a>& c = std::get<a>(consts_);
      constexpr int nz = Const<a>::nz;
      for (std::size_t b = 0; b < N; ++b)
        for (int k = 0; k < Slots; ++k) {
          if (!ch_[b][static_cast<std::size_t>(k)].alive) continue;
          auto z = spawned_[b][static_cast<std::size_t>(k)].template head<nz>();
          tmp_z_<a>().noalias() = c.A1() * z;
          z = tmp_z_<a>();
          y_spawn_[b][static_cast<std::size_t>(k)].noalias() = c.H.template leftCols<nz>() * z;
        }
    });
    y1_ = y - y_rem_;
    if (mask.any()) return predict_all();
    // 3. the active filter
    bool active_ok = true;
    detail::visit_index<N>(active_, [&](auto A) {
      constexpr std::size_t a = decltype(A)::value;
      auto& s = std::get<a>(state_);
      active_ok = std::get<a>(consts_).step(s.active.x, s.active.p, y1_, ll_active_, nis_active_, s.ws);
    });
    if (!active_ok) return Status::numerical_failure;  // remnants advanced, as time did
    // 4. the challengers: lead += their log-likelihood - the active one's
    for_each_case([&](auto I, auto& s) {
      constexpr std::size_t b = decltype(I)::value;
      double best = -std::numeric_limits<double>::infinity();
      for (int k = 0; k < Slots; ++k) {
        Challenger& ch = ch_[b][static_cast<std::size_t>(k)];
        if (!ch.alive) continue;
        double ll = 0.0, nis = 0.0;
        yc_ = y1_ - y_spawn_[b][static_cast<std::size_t>(k)];
        auto& f = s.challenger[static_cast<std::size_t>(k)];
        if (!std::get<b>(consts_).step(f.x, f.p, yc_, ll, nis, s.ws)) {
          ch.alive = false;
          continue;
        }
        ch.lead += ll - ll_active_;
        ++ch.age;
        if (ch.lead < opt_.drop_lead) ch.alive = false;
        else best = std::max(best, ch.lead);
      }
      // an old challenger lives on only while it is its case's best
      for (int k = 0; k < Slots; ++k) {
        Challenger& ch = ch_[b][static_cast<std::size_t>(k)];
        if (ch.alive && ch.age > opt_.window && ch.lead < best) ch.alive = false;
      }
      best_lead_[b] = best;
    });
    best_lead_[active_] = 0.0;
    ++samples_;
    decide();
    if (samples_ % static_cast<std::uint64_t>(opt_.spawn_every) == 0) spawn();
    update_outputs();
    return Status::ok;
  }

 private:
  template <std::size_t I>
  typename Const<I>::P initial_covariance(double force_variance) const noexcept {
    typename Const<I>::P p = Const<I>::P::Zero();
    p.diagonal().template head<Const<I>::nz>().setConstant(opt_.initial_state_variance);
    p.diagonal().template tail<Const<I>::q>().setConstant(force_variance);
    return p;
  }

  template <std::size_t... I>
  void build_all(const NoiseTuple& noises, bool& ok, std::index_sequence<I...>) {
    ((ok = build_case<I>(std::get<I>(noises)) && ok), ...);
  }
  /// Case I's constant matrices (construction time, dynamic sizes: detail::MovingCaseMatrices).
  template <std::size_t I>
  bool build_case(const NoiseFor<Model<I>, Sens<I>>& noise) {
    using M = Model<I>;
    using S = Sens<I>;
    if (!noise.valid()) return false;
    Eigen::MatrixXd Psi;  // empty: the reduced static response stands in
    if constexpr (detail::has_static_response<S>::value) Psi = S::static_response();
    detail::MovingCaseMatrices m;
    if (!m.build(M::A1(), M::Af(), M::Kr(), M::Brf(), S::HU1(), Psi, S::rates, noise.R(), noise.Qz(), noise.Cf(),
                 opt_.initial_force_variance))
      return false;
    std::get<I>(consts_).assign(m, M::U1_out(), detail::force_basis_of<M>());
    return true;
  }

  template <class F, std::size_t... I>
  void for_each_case_impl(F& f, std::index_sequence<I...>) noexcept {
    (f(std::integral_constant<std::size_t, I>{}, std::get<I>(state_)), ...);
  }
  template <class F>
  void for_each_case(F&& f) noexcept {
    for_each_case_impl(f, Seq{});
  }

  template <std::size_t I>
  Vec<2 * Model<I>::r>& tmp_z_() noexcept {
    return std::get<I>(tmp_z_all_);
  }

  /// Static equilibrium of the least-squares force of the first sample's displacement rows.
  void start_from(const Measurement& y) noexcept {
    detail::visit_index<N>(active_, [&](auto A) {
      constexpr std::size_t a = decltype(A)::value;
      using C = Const<a>;
      const C& c = std::get<a>(consts_);
      auto& s = std::get<a>(state_);
      const Vec<C::q> f = c.ls_force * y.template tail<C::nd>();
      s.active.x.setZero();
      s.active.x.template segment<C::r>(C::r) = c.static_xi * f;
      s.active.x.template tail<C::q>() = f;
    });
  }

  Status predict_all() noexcept {
    for_each_case([&](auto I, auto& s) {
      constexpr std::size_t b = decltype(I)::value;
      if (b == active_) std::get<b>(consts_).predict(s.active.x, s.active.p, s.ws);
      for (int k = 0; k < Slots; ++k)
        if (ch_[b][static_cast<std::size_t>(k)].alive)
          std::get<b>(consts_).predict(s.challenger[static_cast<std::size_t>(k)].x, s.challenger[static_cast<std::size_t>(k)].p, s.ws);
    });
    ++samples_;
    update_outputs();
    return Status::predict_only;
  }

  void decide() noexcept {
    double top = -std::numeric_limits<double>::infinity();
    std::size_t best = active_;
    for (std::size_t b = 0; b < N; ++b)
      if (b != active_ && best_lead_[b] > top) top = best_lead_[b], best = b;
    if (!pending_) {
      if (top > opt_.threshold) pending_ = true, waited_ = 0;
      return;
    }
    if (++waited_ < opt_.delay) return;
    if (!(top > 0.0)) {  // the evidence faded: no change after all
      pending_ = false;
      return;
    }
    double second = 0.0;  // the active case's lead is 0
    for (std::size_t b = 0; b < N; ++b)
      if (b != active_ && b != best) second = std::max(second, best_lead_[b]);
    if (top - second >= opt_.margin || waited_ >= opt_.delay + opt_.max_wait) switch_to(best);
  }

  /// The best challenger of case b becomes the active filter; the old active state (its value at
  /// that challenger's spawn, evolved since) joins the old case's remnant.
  void switch_to(std::size_t b) noexcept {
    int slot = -1;
    for (int k = 0; k < Slots; ++k) {
      const Challenger& ch = ch_[b][static_cast<std::size_t>(k)];
      if (ch.alive && (slot < 0 || ch.lead > ch_[b][static_cast<std::size_t>(slot)].lead)) slot = k;
    }
    if (slot < 0) return;
    const std::size_t k = static_cast<std::size_t>(slot);
    detail::visit_index<N>(active_, [&](auto A) {
      constexpr std::size_t a = decltype(A)::value;
      std::get<a>(state_).remnant += spawned_[b][k].template head<Const<a>::nz>();
    });
    detail::visit_index<N>(b, [&](auto B) {
      constexpr std::size_t j = decltype(B)::value;
      auto& s = std::get<j>(state_);
      s.active = s.challenger[k];
    });
    active_ = b;
    ++switches_;
    pending_ = false;
    for (auto& row : ch_)
      for (auto& c : row) c = Challenger{};
    best_lead_.fill(-std::numeric_limits<double>::infinity());
    best_lead_[active_] = 0.0;
  }

  /// One challenger per other case: "the contact moved there now", force carried over.
  void spawn() noexcept {
    detail::visit_index<N>(active_, [&](auto A) {
      constexpr std::size_t a = decltype(A)::value;
      using CA = Const<a>;
      const auto& sa = std::get<a>(state_);
      const Eigen::Vector3d f = std::get<a>(consts_).basis * sa.active.x.template tail<CA::q>();
      const Eigen::Matrix3d Pf = std::get<a>(consts_).basis * sa.active.p.template bottomRightCorner<CA::q, CA::q>() *
                                 std::get<a>(consts_).basis.transpose();
      for_each_case([&](auto I, auto& s) {
        constexpr std::size_t b = decltype(I)::value;
        if constexpr (b != a) {
          using CB = Const<b>;
          const CB& cb = std::get<b>(consts_);
          // a free slot, else the one with the lowest lead that is not the case's best
          int slot = -1;
          for (int k = 0; k < Slots && slot < 0; ++k)
            if (!ch_[b][static_cast<std::size_t>(k)].alive) slot = k;
          if (slot < 0) {  // all alive: best_lead_[b] is the case's best
            double low = std::numeric_limits<double>::infinity();
            for (int k = 0; k < Slots; ++k) {
              const double l = ch_[b][static_cast<std::size_t>(k)].lead;
              if (l < best_lead_[b] && l < low) low = l, slot = k;
            }
          }
          if (slot < 0) return;
          const std::size_t k = static_cast<std::size_t>(slot);
          auto& fil = s.challenger[k];
          fil.x.setZero();
          fil.x.template tail<CB::q>() = cb.basis.transpose() * f;
          fil.p = initial_covariance<b>(0.0);
          fil.p.template bottomRightCorner<CB::q, CB::q>() =
              cb.basis.transpose() * Pf * cb.basis +
              Mat<CB::q, CB::q>::Identity() * (opt_.challenger_force_sigma * opt_.challenger_force_sigma);
          spawned_[b][k].setZero();
          spawned_[b][k].template head<CA::nz>() = sa.active.x.template head<CA::nz>();
          ch_[b][k] = Challenger{0.0, 0, true};
        }
      });
    });
  }

  void update_outputs() noexcept {
    shape_.setZero();
    for_each_case([&](auto I, auto& s) {
      constexpr std::size_t i = decltype(I)::value;
      using C = Const<i>;
      const C& c = std::get<i>(consts_);
      shape_.noalias() += c.U1_out * s.remnant.template tail<C::r>();
      if (i == active_) {
        shape_.noalias() += c.U1_out * s.active.x.template segment<C::r>(C::r);
        force_ = c.basis * s.active.x.template tail<C::q>();
      }
    });
  }

  template <class S>
  struct ztuple;
  template <std::size_t... I>
  struct ztuple<std::index_sequence<I...>> {
    using type = std::tuple<Vec<2 * Model<I>::r>...>;
  };

  MovingContactOptions opt_;
  Status status_ = Status::not_initialized;
  typename noise_tuple<Seq>::consts consts_;
  typename state_tuple<Seq>::type state_;
  typename ztuple<Seq>::type tmp_z_all_;
  std::array<std::array<Challenger, Slots>, N> ch_{};
  std::array<std::array<Vec<ZMAX>, Slots>, N> spawned_{};
  std::array<std::array<Measurement, Slots>, N> y_spawn_{};
  Measurement y_rem_ = Measurement::Zero(), y1_ = Measurement::Zero(), yc_ = Measurement::Zero();
  std::array<double, N> best_lead_{};
  Eigen::Vector3d force_ = Eigen::Vector3d::Zero();
  Vec<3 * outputs> shape_ = Vec<3 * outputs>::Zero();
  std::size_t active_ = 0;
  bool initialized_ = false, pending_ = false;
  int waited_ = 0;
  double ll_active_ = 0.0;
  double nis_active_ = 0.0;
  std::uint64_t samples_ = 0, switches_ = 0;
};

}  // namespace proprio
