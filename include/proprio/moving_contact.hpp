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
// Memory: everything is a member (cases x Slots challengers, each with its own (2r+q)^2
// covariance), of fixed size in MovingContactEstimator, sized at construction in
// DynamicMovingContactEstimator (the same detector, detail::MovingContactCore, at run-time sizes);
// construct it once (static storage or the heap at start-up). A step does not allocate, lock or
// throw. Limits: no pressure chambers (their response would have to be carried across a switch as
// well; static_assert); a masked IMU makes the step predict-only.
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
#include <vector>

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
/// displacement rows, NO3 output rows): cases of the same shape share one instantiation. Each
/// size is a compile-time constant or Eigen::Dynamic (DynamicMovingContactEstimator); the run-time
/// sizes r, q, nz, n, ny, nd are set by assign() and equal the compile-time ones when those are
/// fixed, so that one body serves both (`topRows<NZ>(nz)` is a fixed block when NZ is fixed;
/// Eigen's head<N>(n) ignores n).
template <int R, int Q_, int NY, int ND, int NO3>
struct MovingCase {
  static constexpr int NR = R, NQ = Q_, NZ = times(2, R), NX = plus(NZ, Q_), NMY = NY, NMD = ND, NMO3 = NO3;
  using X = Vec<NX>;
  using P = Mat<NX, NX>;
  using Z = Vec<NZ>;
  using Y = Vec<NY>;
  Eigen::Index r = R, q = Q_, nz = NZ, n = NX, ny = NY, nd = ND;

  Mat<NX, NX> F, Q;          // [[A1, Af], [0, I]], blkdiag(Q_z, C_f)
  auto A1() const noexcept { return F.template topLeftCorner<NZ, NZ>(nz, nz); }  // a remnant's transition
  auto Hz() const noexcept { return H.template leftCols<NZ>(nz); }              // a remnant seen at the sensors
  Mat<NY, NX> H;             // [[H U_1, 0, 0], [0, H U_1, D]]
  Mat<NX, NY> G;             // H^T R^-1
  Mat<NX, NX> J;             // H^T R^-1 H
  Mat<NY, NY> Rinv;
  double logdet_R = 0.0;
  Mat<Q_, ND> ls_force;      // (Psi^T Rd^-1 Psi + I / s0^2)^-1 Psi^T Rd^-1: the force of y_d, prior N(0, s0^2 I)
  Mat<R, Q_> static_xi;      // Kr^-1 Brf
  Mat<NO3, R> U1_out;
  Mat<3, Q_> basis;          // force coordinates -> contact x, y, z

  /// Construction: the matrices of MovingCaseMatrices::build(), the output rows of U_1 and the
  /// force basis, copied into the members (sized here at dynamic sizes).
  void assign(const MovingCaseMatrices& m, const Eigen::MatrixXd& U1_out_rows, const Eigen::MatrixXd& force_basis) {
    r = m.static_xi.rows(), q = m.static_xi.cols(), nz = 2 * r, n = nz + q, ny = m.H.rows(), nd = m.ls_force.cols();
    F = m.F; Q = m.Q; H = m.H; G = m.G; J = m.J; Rinv = m.Rinv; logdet_R = m.logdet_R;
    ls_force = m.ls_force; static_xi = m.static_xi;
    U1_out = U1_out_rows;
    basis = force_basis;
  }

  /// The filter's scratch (members of the estimator, sized once, so that a step does not allocate).
  struct Workspace {
    X xm, b, jx, dx;
    P pm, info, pp;
    Y ry;
    Vec<Q_> f;
    Mat<Q_, 3> qb;
    Mat<3, Q_> bq;
    Eigen::LLT<P> llt_pm, llt_info;
    void size_for(const MovingCase& c) {
      xm.setZero(c.n), b.setZero(c.n), jx.setZero(c.n), dx.setZero(c.n);
      pm.setZero(c.n, c.n), info.setZero(c.n, c.n), pp.setZero(c.n, c.n);
      ry.setZero(c.ny);
      f.setZero(c.q);
      qb.setZero(c.q, 3);
      bq.setZero(3, c.q);
      llt_pm = Eigen::LLT<P>(c.n);
      llt_info = Eigen::LLT<P>(c.n);
    }
  };

  /// One Kalman step in information form on the remnant-free measurement y1 (header comment).
  /// Writes the posterior into (x, p), the innovation log-likelihood into ll and the normalized
  /// innovation squared nu^T S^-1 nu into nis; false (x, p untouched) if a factorization fails.
  bool step(X& x, P& p, const Y& y1, double& ll, double& nis, Workspace& ws) const noexcept {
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
  /// p = the initial covariance: state_variance on [xi'; xi], force_variance on f.
  void initial_covariance(P& p, double state_variance, double force_variance) const noexcept {
    p.setZero();
    for (Eigen::Index i = 0; i < n; ++i) p(i, i) = i < nz ? state_variance : force_variance;
  }
};

/// One case's filters: the active one (while the case is active), the challengers "moved here at
/// their spawn", the remnant of the case's earlier visits and the scratch of its steps.
template <class C, int Slots>
struct MovingCaseState {
  struct Filter {
    typename C::X x;
    typename C::P p;
  };
  Filter active;
  std::array<Filter, Slots> challenger;
  typename C::Z remnant, tmp_z;
  typename C::Workspace ws;
  void size_for(const C& c) {
    active.x.setZero(c.n), active.p.setZero(c.n, c.n);
    for (Filter& f : challenger) f.x.setZero(c.n), f.p.setZero(c.n, c.n);
    remnant.setZero(c.nz);
    tmp_z.setZero(c.nz);
    ws.size_for(c);
  }
};

/// The cases of a MovingContactEstimator: one MovingCase type per case, in a tuple (each case's
/// sizes are its own compile-time constants); visit() and for_each() give the algorithm each
/// case's constants and state as their own types.
template <int Slots, class... C>
struct FixedMovingCases {
  static constexpr std::size_t N = sizeof...(C);
  static constexpr int NY = std::tuple_element_t<0, std::tuple<C...>>::NMY;
  static constexpr int ZMAX = std::max({C::NZ...});
  static constexpr int NO3 = std::tuple_element_t<0, std::tuple<C...>>::NMO3;
  template <class T>
  using PerCase = std::array<T, N>;
  template <class T>
  static void size_per_case(PerCase<T>&, std::size_t) noexcept {}

  std::tuple<C...> consts;
  std::tuple<MovingCaseState<C, Slots>...> states;

  std::size_t size() const noexcept { return N; }
  /// f(const case constants&, case state&) of case i < N.
  template <class F>
  void visit(std::size_t i, F&& f) noexcept {
    visit_index<N>(i, [&](auto I) { f(std::get<decltype(I)::value>(consts), std::get<decltype(I)::value>(states)); });
  }
  /// f(i, const case constants&, case state&) of every case in order.
  template <class F>
  void for_each(F&& f) noexcept {
    for_each_impl(f, std::make_index_sequence<N>{});
  }

 private:
  template <class F, std::size_t... I>
  void for_each_impl(F& f, std::index_sequence<I...>) noexcept {
    (f(I, std::get<I>(consts), std::get<I>(states)), ...);
  }
};

/// The cases of a DynamicMovingContactEstimator: one MovingCase of run-time sizes per case, in
/// vectors sized at construction.
template <int Slots>
struct DynamicMovingCases {
  using Case = MovingCase<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>;
  static constexpr int NY = Eigen::Dynamic;
  static constexpr int ZMAX = Eigen::Dynamic;
  static constexpr int NO3 = Eigen::Dynamic;
  template <class T>
  using PerCase = std::vector<T>;
  template <class T>
  static void size_per_case(PerCase<T>& v, std::size_t n) {
    v.assign(n, T{});
  }

  std::vector<Case> consts;
  std::vector<MovingCaseState<Case, Slots>> states;

  std::size_t size() const noexcept { return consts.size(); }
  template <class F>
  void visit(std::size_t i, F&& f) noexcept {
    f(consts[i], states[i]);
  }
  template <class F>
  void for_each(F&& f) noexcept {
    for (std::size_t i = 0; i < consts.size(); ++i) f(i, consts[i], states[i]);
  }
};

/// The moving-contact detector of the header comment, written once over its cases' storage
/// (FixedMovingCases or DynamicMovingCases): MovingContactEstimator and
/// DynamicMovingContactEstimator build the cases' constants and call init(); the algorithm is
/// this class's.
template <class Cases, int Slots>
class MovingContactCore {
  static_assert(Slots >= 2, "proprio: MovingContactEstimator needs at least 2 challenger slots per case");

 public:
  using Measurement = Vec<Cases::NY>;
  using Leads = typename Cases::template PerCase<double>;
  using Shape = Vec<Cases::NO3>;

  Status status() const noexcept { return status_; }
  std::size_t active_case() const noexcept { return active_; }
  std::uint64_t switches() const noexcept { return switches_; }
  std::uint64_t samples() const noexcept { return samples_; }
  /// Every case's best challenger lead over the active filter (-infinity: none alive; the active
  /// case's is 0).
  const Leads& leads() const noexcept { return best_lead_; }
  /// The active filter's last innovation log-likelihood (without the -ny/2 log 2 pi constant).
  double last_log_likelihood() const noexcept { return ll_active_; }
  /// The active filter's last normalized innovation squared nu^T S^-1 nu over all ny rows
  /// (MATH.md §11: chi-square with ny degrees of freedom for a consistent filter).
  double last_nis() const noexcept { return nis_active_; }
  /// Contact force of the active case in contact x, y, z (force_basis() of the case).
  const Eigen::Vector3d& force() const noexcept { return force_; }
  /// Output-node displacements: the active state plus every remnant (superposition).
  const Shape& node_displacements() const noexcept { return shape_; }

  /// Case i's share of the shape, in its reduced coordinates: its remnant's xi, plus the active
  /// filter's xi when i is the active case (so sum_i U_1,i xi_i is the estimated shape). `xi`
  /// gets r_i entries (construction-time sizes: no allocation once sized).
  template <class V>
  void case_shape(std::size_t i, V& xi) noexcept {
    cases_.visit(i, [&](const auto& c, auto& s) {
      using C = std::decay_t<decltype(c)>;
      xi = s.remnant.template bottomRows<C::NR>(c.r);
      if (i == active_) xi += s.active.x.template middleRows<C::NR>(c.r, c.r);
    });
  }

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
    active_ = opt_.initial_case < n_cases_ ? opt_.initial_case : 0;
    std::fill(best_lead_.begin(), best_lead_.end(), -std::numeric_limits<double>::infinity());
    for (auto& row : ch_)
      for (auto& c : row) c = Challenger{};
    cases_.for_each([&](std::size_t, const auto& c, auto& s) {
      s.remnant.setZero();
      s.active.x.setZero();
      c.initial_covariance(s.active.p, opt_.initial_state_variance, opt_.initial_force_variance);
    });
  }

  /// One sample. Status::ok (updated), predict_only (an IMU masked: every filter predicted, no
  /// evidence counted), rejected_nan (state unchanged), numerical_failure (the active filter's
  /// factorization failed: it kept its state; the remnants advanced, as time did), not_initialized.
  template <class D>
  Status step(const Eigen::MatrixBase<D>& y, ImuMask mask = ImuMask{}) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    if (!detail::measurement_finite(y, layout_, mask)) return Status::rejected_nan;
    if (!initialized_) {
      if (opt_.initialize_from_first_sample && !mask.any()) start_from(y);
      initialized_ = true;
    }
    // 1. the remnants evolve freely; their sum seen at the sensors
    y_rem_.setZero();
    cases_.for_each([&](std::size_t, const auto& c, auto& s) {
      s.tmp_z.noalias() = c.A1() * s.remnant;
      s.remnant = s.tmp_z;
      // a decayed remnant is flushed to zero before it reaches subnormal numbers, whose arithmetic
      // is many times slower (after about 40 min on the bar's slowest mode)
      if (!(s.remnant.squaredNorm() > 1e-200)) s.remnant.setZero();
      y_rem_.noalias() += c.Hz() * s.remnant;
    });
    // 2. the challengers' own remnant (the active state at their spawn), in the active case's space
    cases_.visit(active_, [&](const auto& c, auto& sa) {
      using C = std::decay_t<decltype(c)>;
      for (std::size_t b = 0; b < n_cases_; ++b)
        for (std::size_t k = 0; k < static_cast<std::size_t>(Slots); ++k) {
          if (!ch_[b][k].alive) continue;
          auto z = spawned_[b][k].template topRows<C::NZ>(c.nz);
          sa.tmp_z.noalias() = c.A1() * z;
          z = sa.tmp_z;
          y_spawn_[b][k].noalias() = c.Hz() * z;
        }
    });
    y1_ = y - y_rem_;
    if (mask.any()) return predict_all();
    // 3. the active filter
    bool active_ok = true;
    cases_.visit(active_, [&](const auto& c, auto& s) {
      active_ok = c.step(s.active.x, s.active.p, y1_, ll_active_, nis_active_, s.ws);
    });
    if (!active_ok) return Status::numerical_failure;  // remnants advanced, as time did
    // 4. the challengers: lead += their log-likelihood - the active one's
    cases_.for_each([&](std::size_t b, const auto& c, auto& s) {
      double best = -std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < static_cast<std::size_t>(Slots); ++k) {
        Challenger& ch = ch_[b][k];
        if (!ch.alive) continue;
        double ll = 0.0, nis = 0.0;
        yc_ = y1_ - y_spawn_[b][k];
        auto& f = s.challenger[k];
        if (!c.step(f.x, f.p, yc_, ll, nis, s.ws)) {
          ch.alive = false;
          continue;
        }
        ch.lead += ll - ll_active_;
        ++ch.age;
        if (ch.lead < opt_.drop_lead) ch.alive = false;
        else best = std::max(best, ch.lead);
      }
      // an old challenger lives on only while it is its case's best
      for (Challenger& ch : ch_[b])
        if (ch.alive && ch.age > opt_.window && ch.lead < best) ch.alive = false;
      best_lead_[b] = best;
    });
    best_lead_[active_] = 0.0;
    ++samples_;
    decide();
    if (samples_ % static_cast<std::uint64_t>(opt_.spawn_every) == 0) spawn();
    update_outputs();
    return Status::ok;
  }

 protected:
  MovingContactCore() = default;

  /// After the fronts filled cases_ (`built`: ok when every case's matrices were built, else why
  /// not): the options checked, the per-case arrays and workspaces sized for the cases, the state
  /// reset. `layout`: the measurement layout every case shares; `outputs3`: 3 x the output nodes;
  /// `case_count`: the cases given (cases_ holds them only when they were built).
  void init(const MovingContactOptions& options, Status built, MeasurementLayout layout, Eigen::Index outputs3,
            std::size_t case_count) {
    opt_ = options;
    status_ = built;
    n_cases_ = cases_.size();
    layout_ = layout;
    const int needed = (options.spawn_every > 0 ? (options.window + options.spawn_every - 1) / options.spawn_every : 0) + 1;
    if ((built == Status::ok || built == Status::invalid_noise) && (options.initial_case >= case_count || options.spawn_every < 1 || options.window < 1 || needed > Slots ||
        !(options.threshold > 0.0) || options.delay < 0 || !(options.margin >= 0.0) || options.max_wait < 0 ||
        !(options.drop_lead < 0.0) || !(options.challenger_force_sigma > 0.0) ||
        !(options.initial_state_variance > 0.0) || !(options.initial_force_variance > 0.0) ||
        !std::isfinite(options.challenger_force_sigma)))
      status_ = Status::invalid_argument;
    Eigen::Index zmax = 0;
    cases_.for_each([&](std::size_t, const auto& c, auto& s) {
      zmax = std::max(zmax, c.nz);
      s.size_for(c);
    });
    Cases::size_per_case(ch_, n_cases_);
    Cases::size_per_case(spawned_, n_cases_);
    Cases::size_per_case(y_spawn_, n_cases_);
    Cases::size_per_case(best_lead_, n_cases_);
    for (auto& row : spawned_)
      for (auto& z : row) z.setZero(zmax);
    for (auto& row : y_spawn_)
      for (auto& v : row) v.setZero(layout.rows());
    y_rem_.setZero(layout.rows()), y1_.setZero(layout.rows()), yc_.setZero(layout.rows());
    shape_.setZero(outputs3);
    reset();
  }

  Cases cases_;

 private:
  struct Challenger {
    double lead = 0.0;
    int age = 0;
    bool alive = false;
  };

  /// Static equilibrium of the least-squares force of the first sample's displacement rows.
  template <class D>
  void start_from(const Eigen::MatrixBase<D>& y) noexcept {
    cases_.visit(active_, [&](const auto& c, auto& s) {
      using C = std::decay_t<decltype(c)>;
      s.ws.f.noalias() = c.ls_force * y.template bottomRows<C::NMD>(c.nd);
      s.active.x.setZero();
      s.active.x.template middleRows<C::NR>(c.r, c.r).noalias() = c.static_xi * s.ws.f;
      s.active.x.template bottomRows<C::NQ>(c.q) = s.ws.f;
    });
  }

  Status predict_all() noexcept {
    cases_.for_each([&](std::size_t b, const auto& c, auto& s) {
      if (b == active_) c.predict(s.active.x, s.active.p, s.ws);
      for (std::size_t k = 0; k < static_cast<std::size_t>(Slots); ++k)
        if (ch_[b][k].alive) c.predict(s.challenger[k].x, s.challenger[k].p, s.ws);
    });
    ++samples_;
    update_outputs();
    return Status::predict_only;
  }

  void decide() noexcept {
    double top = -std::numeric_limits<double>::infinity();
    std::size_t best = active_;
    for (std::size_t b = 0; b < n_cases_; ++b)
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
    for (std::size_t b = 0; b < n_cases_; ++b)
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
    cases_.visit(active_, [&](const auto& c, auto& s) {
      using C = std::decay_t<decltype(c)>;
      s.remnant += spawned_[b][k].template topRows<C::NZ>(c.nz);
    });
    cases_.visit(b, [&](const auto&, auto& s) { s.active = s.challenger[k]; });
    active_ = b;
    ++switches_;
    pending_ = false;
    for (auto& row : ch_)
      for (auto& c : row) c = Challenger{};
    std::fill(best_lead_.begin(), best_lead_.end(), -std::numeric_limits<double>::infinity());
    best_lead_[active_] = 0.0;
  }

  /// One challenger per other case: "the contact moved there now", force carried over.
  void spawn() noexcept {
    cases_.visit(active_, [&](const auto& ca, auto& sa) {
      using CA = std::decay_t<decltype(ca)>;
      const Eigen::Vector3d f = ca.basis * sa.active.x.template bottomRows<CA::NQ>(ca.q);
      sa.ws.bq.noalias() = ca.basis * sa.active.p.template bottomRightCorner<CA::NQ, CA::NQ>(ca.q, ca.q);
      const Eigen::Matrix3d Pf = sa.ws.bq * ca.basis.transpose();
      cases_.for_each([&](std::size_t b, const auto& cb, auto& s) {
        using CB = std::decay_t<decltype(cb)>;
        if (b == active_) return;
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
        fil.x.template bottomRows<CB::NQ>(cb.q).noalias() = cb.basis.transpose() * f;
        cb.initial_covariance(fil.p, opt_.initial_state_variance, 0.0);
        s.ws.qb.noalias() = cb.basis.transpose() * Pf;
        auto pf = fil.p.template bottomRightCorner<CB::NQ, CB::NQ>(cb.q, cb.q);
        pf.noalias() = s.ws.qb * cb.basis;
        pf.diagonal().array() += opt_.challenger_force_sigma * opt_.challenger_force_sigma;
        spawned_[b][k].setZero();
        spawned_[b][k].template topRows<CA::NZ>(ca.nz) = sa.active.x.template topRows<CA::NZ>(ca.nz);
        ch_[b][k] = Challenger{0.0, 0, true};
      });
    });
  }

  void update_outputs() noexcept {
    shape_.setZero();
    cases_.for_each([&](std::size_t i, const auto& c, auto& s) {
      using C = std::decay_t<decltype(c)>;
      shape_.noalias() += c.U1_out * s.remnant.template bottomRows<C::NR>(c.r);
      if (i == active_) {
        shape_.noalias() += c.U1_out * s.active.x.template middleRows<C::NR>(c.r, c.r);
        force_.noalias() = c.basis * s.active.x.template bottomRows<C::NQ>(c.q);
      }
    });
  }

  MovingContactOptions opt_;
  Status status_ = Status::not_initialized;
  std::size_t n_cases_ = 0;
  MeasurementLayout layout_{};
  typename Cases::template PerCase<std::array<Challenger, Slots>> ch_{};
  typename Cases::template PerCase<std::array<Vec<Cases::ZMAX>, Slots>> spawned_{};
  typename Cases::template PerCase<std::array<Measurement, Slots>> y_spawn_{};
  Measurement y_rem_, y1_, yc_;
  Leads best_lead_{};
  Eigen::Vector3d force_ = Eigen::Vector3d::Zero();
  Shape shape_;
  std::size_t active_ = 0;
  bool initialized_ = false, pending_ = false;
  int waited_ = 0;
  double ll_active_ = 0.0;
  double nis_active_ = 0.0;
  std::uint64_t samples_ = 0, switches_ = 0;
};

}  // namespace detail

namespace detail {

/// The FixedMovingCases of a cases type: case I's MovingCase keyed on its model's and sensor
/// set's sizes. A cases type the estimator refuses (its static_asserts) gets a placeholder, so
/// that the refusal is the first diagnostic.
template <class Cases, int Slots, class = void>
struct fixed_moving_cases {
  using type = FixedMovingCases<Slots, MovingCase<1, 1, 6, 6, 0>, MovingCase<1, 1, 6, 6, 0>>;
};
template <class Models, class Sensors, int Slots, class Seq>
struct fixed_moving_cases_of;
template <class Models, class Sensors, int Slots, std::size_t... I>
struct fixed_moving_cases_of<Models, Sensors, Slots, std::index_sequence<I...>> {
  using type = FixedMovingCases<
      Slots, MovingCase<r_of<std::tuple_element_t<I, Models>>(), q_of<std::tuple_element_t<I, Models>>(),
                        measurement_rows_v<std::tuple_element_t<I, Sensors>>, 6 * imus_of<std::tuple_element_t<I, Sensors>>(),
                        3 * outputs_of<std::tuple_element_t<I, Models>>()>...>;
};
template <class Cases, int Slots>
struct fixed_moving_cases<Cases, Slots,
                          std::enable_if_t<has_case_lists<Cases>::value && (std::tuple_size_v<typename Cases::models> >= 2) &&
                                           std::tuple_size_v<typename Cases::models> == std::tuple_size_v<typename Cases::sensors>>> {
  using type = typename fixed_moving_cases_of<typename Cases::models, typename Cases::sensors, Slots,
                                              std::make_index_sequence<std::tuple_size_v<typename Cases::models>>>::type;
};

}  // namespace detail

/// Cases: `using models = std::tuple<Case0, ...>; using sensors = std::tuple<Case0_sensors, ...>;`
/// (the generated `robots::<robot>::cases`). Slots: challengers held per case (at least
/// ceil(window / spawn_every) + 1: with the defaults, the youngest and the case's best). Every
/// size is the cases' compile-time constant; DynamicMovingContactEstimator is the same detector at
/// run-time sizes.
template <class Cases, int Slots = 2>
class MovingContactEstimator
    : public detail::MovingContactCore<typename detail::fixed_moving_cases<Cases, Slots>::type, Slots> {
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

  using Seq = std::make_index_sequence<N>;
  using Base = detail::MovingContactCore<typename detail::fixed_moving_cases<Cases, Slots>::type, Slots>;
  template <class S>
  struct noise_tuple;
  template <std::size_t... I>
  struct noise_tuple<std::index_sequence<I...>> {
    using type = std::tuple<NoiseFor<Model<I>, Sens<I>>...>;
  };

 public:
  static constexpr std::size_t cases = N;
  static constexpr int ny = measurement_rows_v<Sens<0>>;
  static constexpr int outputs = Model<0>::outputs;
  static constexpr int slots = Slots;
  using Measurement = Vec<ny>;
  using NoiseTuple = typename noise_tuple<Seq>::type;

  MovingContactEstimator(const NoiseTuple& noises, const MovingContactOptions& options) {
    bool ok = true;
    build_all(noises, options, ok, Seq{});
    this->init(options, ok ? Status::ok : Status::invalid_noise, MeasurementLayout{Sens<0>::imus, Sens<0>::rates}, 3 * outputs, N);
  }

  /// One sample (MovingContactCore::step()).
  Status step(const Measurement& y, ImuMask mask = ImuMask{}) noexcept { return Base::step(y, mask); }

 private:
  template <std::size_t... I>
  void build_all(const NoiseTuple& noises, const MovingContactOptions& options, bool& ok, std::index_sequence<I...>) {
    ((ok = build_case<I>(std::get<I>(noises), options) && ok), ...);
  }
  /// Case I's constant matrices (construction time, dynamic sizes: detail::MovingCaseMatrices).
  template <std::size_t I>
  bool build_case(const NoiseFor<Model<I>, Sens<I>>& noise, const MovingContactOptions& options) {
    using M = Model<I>;
    using S = Sens<I>;
    if (!noise.valid()) return false;
    Eigen::MatrixXd Psi;  // empty: the reduced static response stands in
    if constexpr (detail::has_static_response<S>::value) Psi = S::static_response();
    detail::MovingCaseMatrices m;
    if (!m.build(M::A1(), M::Af(), M::Kr(), M::Brf(), S::HU1(), Psi, S::rates, noise.R(), noise.Qz(), noise.Cf(),
                 options.initial_force_variance))
      return false;
    std::get<I>(this->cases_.consts).assign(m, M::U1_out(), detail::force_basis_of<M>());
    return true;
  }
};

/// One contact case of a DynamicMovingContactEstimator: its run-time-sized model, sensor set and
/// noise (dynamic.hpp's types), and its force basis (3 x q, contact x, y, z of the q force
/// coordinates, MATH.md §7; empty: the identity, q = 3).
struct DynamicContactCase {
  DynamicModel model;
  DynamicSensors sensors;
  DynamicNoise noise;
  Eigen::MatrixXd force_basis;
};

/// MovingContactEstimator with every size given at run time: the same detector
/// (detail::MovingContactCore), for a model known only at run time (`proprio estimate --moving`,
/// docs/replay.md). Construction allocates (and checks at run time what the fixed form's
/// static_asserts check: at least two cases, the same measurement rows and output nodes, no
/// chambers, sizes consistent: status() size_mismatch or invalid_argument); a step does not.
template <int Slots = 2>
class DynamicMovingContactEstimator : public detail::MovingContactCore<detail::DynamicMovingCases<Slots>, Slots> {
  using Base = detail::MovingContactCore<detail::DynamicMovingCases<Slots>, Slots>;

 public:
  DynamicMovingContactEstimator(const std::vector<DynamicContactCase>& cases, const MovingContactOptions& options) {
    const Status shape = check(cases);
    bool ok = shape == Status::ok;
    if (ok) {
      this->cases_.consts.resize(cases.size());
      this->cases_.states.resize(cases.size());
      for (std::size_t i = 0; i < cases.size() && ok; ++i) {
        const DynamicContactCase& c = cases[i];
        const Eigen::Index q = c.model.q();
        detail::MovingCaseMatrices m;
        ok = c.noise.valid() && m.build(c.model.A1, c.model.Af, c.model.Kr, c.model.Brf, c.sensors.HU1, c.sensors.static_response,
                                        c.sensors.rates, c.noise.R(), c.noise.Qz(), c.noise.Cf(), options.initial_force_variance);
        if (ok)
          this->cases_.consts[i].assign(m, c.model.U1_out,
                                        c.force_basis.size() ? c.force_basis : Eigen::MatrixXd(Eigen::MatrixXd::Identity(3, q)));
      }
      if (!ok) this->cases_.consts.clear(), this->cases_.states.clear();
    }
    const MeasurementLayout layout = cases.empty() ? MeasurementLayout{} : cases.front().sensors.layout();
    this->init(options, shape != Status::ok ? shape : ok ? Status::ok : Status::invalid_noise, layout,
               cases.empty() ? 0 : cases.front().model.U1_out.rows(), cases.size());
  }

  std::size_t case_count() const noexcept { return this->cases_.size(); }
  Eigen::Index measurement_rows() const noexcept { return rows_; }

  /// One sample (MovingContactCore::step()); size_mismatch when y has not the cases' rows.
  Status step(const Eigen::Ref<const Eigen::VectorXd>& y, ImuMask mask = ImuMask{}) noexcept {
    if (this->status() == Status::ok && y.size() != rows_) return Status::size_mismatch;
    return Base::step(y, mask);
  }

 private:
  Status check(const std::vector<DynamicContactCase>& cases) {
    if (cases.size() < 2) return Status::invalid_argument;
    const DynamicContactCase& first = cases.front();
    rows_ = first.sensors.rows();
    for (const DynamicContactCase& c : cases) {
      if (c.model.validate() != Status::ok || c.sensors.validate(c.model.r()) != Status::ok) return Status::size_mismatch;
      if (c.model.p() != 0) return Status::invalid_argument;  // chambers: not supported (MovingContactEstimator)
      const Eigen::Index r = c.model.r(), q = c.model.q();
      if (c.sensors.imus != first.sensors.imus || c.sensors.rates != first.sensors.rates ||
          c.model.U1_out.rows() != first.model.U1_out.rows() || c.noise.R().rows() != rows_ || c.noise.R().cols() != rows_ ||
          c.noise.Qz().rows() != 2 * r || c.noise.Qz().cols() != 2 * r || c.noise.Cf().rows() != q || c.noise.Cf().cols() != q ||
          (c.force_basis.size() && (c.force_basis.rows() != 3 || c.force_basis.cols() != q)) ||
          (c.force_basis.size() == 0 && q != 3) ||
          (c.sensors.static_response.size() && c.sensors.static_response.cols() != q))
        return Status::size_mismatch;
    }
    return Status::ok;
  }
  Eigen::Index rows_ = 0;
};

}  // namespace proprio
