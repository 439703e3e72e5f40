// A-posteriori errors of reduced models against the full model (MATH.md §3, docs/reduction.md):
// the frequency response by sparse complex solves at sampled frequencies, and the time response
// of the output positions, the full-order PMI simulator (simulate.hpp, MATH.md §2) against the
// reduced PMI model (§4), on the simulator's random band-limited input scenario.
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SparseLU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <numbers>
#include <optional>
#include <string>

#include "proprio/codegen/modes.hpp"
#include "proprio/codegen/simulate.hpp"
#include "reduce_detail.hpp"

namespace proprio::codegen {

using reduce_detail::apply_output;
using reduce_detail::PhaseTimer;

namespace {

using Complex = std::complex<double>;
using ComplexSparse = Eigen::SparseMatrix<Complex>;

double spectral_norm(const Eigen::MatrixXcd& H) {
  // H is outputs x inputs with few inputs: the largest eigenvalue of the small Gram H^* H.
  if (H.size() == 0) return 0.0;
  const Eigen::MatrixXcd G = H.adjoint() * H;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXcd> eig(G, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(eig.eigenvalues().maxCoeff(), 0.0));
}

std::vector<double> sample_frequencies(double lo, double hi, int count, const Eigen::VectorXd& natural_hz) {
  std::vector<double> f;
  if (count == 1) {
    f.push_back(lo);
  } else {
    for (int i = 0; i < count; ++i)
      f.push_back(lo * std::pow(hi / lo, static_cast<double>(i) / static_cast<double>(count - 1)));
  }
  // Resonance peaks are narrow with light damping; a log grid alone can step over them.
  for (Eigen::Index i = 0; i < natural_hz.size(); ++i)
    if (natural_hz(i) > lo && natural_hz(i) < hi) f.push_back(natural_hz(i));
  std::sort(f.begin(), f.end());
  f.erase(std::unique(f.begin(), f.end(), [](double a, double b) { return std::abs(a - b) <= 1e-9 * b; }), f.end());
  return f;
}


/// The full-order PMI scheme of MATH.md §2 (the scheme of PmiSimulator, simulate.hpp) for
/// `cols` load histories at once, from rest: column c of the state is history c, so one factor
/// of M1 = M/T + C/2 + K T/4 and one multi-column solve per step serve all of them.
///   M1 v_{k+1} = u_k - M2 v_k - K x_k,   x_{k+1} = x_k + (T/2) (v_k + v_{k+1}).
/// loads(k, U) fills the n x cols loads u_k; observe(X) sees x_{k+1} after each step. Returns
/// whether the state stayed finite.
template <class StateMatrix, class Loads, class Observe>
bool full_pmi(const SparseMatrix& M2, const SparseMatrix& K, const SparseCholesky& M1f, double dt,
              long steps, int cols, Loads&& loads, Observe&& observe) {
  const Eigen::Index n = K.rows();
  StateMatrix X = StateMatrix::Zero(n, cols), V = StateMatrix::Zero(n, cols), R(n, cols);
  Eigen::MatrixXd load(n, cols), rhs(n, cols), S(n, cols), Xc(n, cols);
  for (long k = 0; k < steps; ++k) {
    loads(k, load);
    R = load;
    R.noalias() -= M2 * V;
    R.noalias() -= K * X;
    rhs = R;
    M1f.solve(rhs, S);
    X += (dt / 2.0) * (V + S);
    V = S;
    Xc = X;
    observe(Xc);
  }
  return X.allFinite();
}

/// The full model's frequency response at the samples, for every case:
/// X(w) = (K - w^2 M + i w C)^{-1} B_w. Complex sparse LU per sample (direct), or with the
/// workspace's modes (docs/reduction.md): with C = alpha M + beta K,
///   K - w^2 M + i w C = (1 + i w beta) (K + z M),   z = (i w alpha - w^2) / (1 + i w beta),
/// and with the k modes Phi (Phi^T M Phi = I, Phi^T K Phi = Lambda) and the M-orthogonal
/// projector P = I - Phi Phi^T M onto the rest,
///   (K + z M)^{-1} b = Phi (Lambda + z)^{-1} Phi^T b + sum_j (-z)^j (P K^{-1} M)^j P K^{-1} b,
/// a series that converges like (|z| / lambda_{k+1})^j, so it is used for |z| <= lambda_k / 2
/// (all samples when the modes are all n: then the series is empty). The vectors of the series do
/// not depend on w: a few solves with K's factor per case serve every sample.
class FrequencyResponse {
 public:
  FrequencyResponse(const StructuralModel& model, ReductionWorkspace::Impl* ws, const std::vector<double>& freqs,
                    bool direct_only)
      : model_(model), ws_(ws), freqs_(freqs), modal_(freqs.size(), false) {
    if (direct_only || ws == nullptr || ws->size() == 0) return;
    const Modes& modes = ws->modes();
    lambda_k_ = modes.eigenvalues(modes.eigenvalues.size() - 1);
    double zmax = 0.0;
    for (std::size_t s = 0; s < freqs.size(); ++s) {
      const double z = std::abs(z_of(freqs[s]));
      if (ws->complete || z <= 0.5 * lambda_k_) {
        modal_[s] = true;
        zmax = std::max(zmax, z);
      }
    }
    // Terms for a tail below 1e-13 of the first: rho^J / (1 - rho) <= 1e-13, rho <= 1/2.
    const double rho = zmax / lambda_k_;
    terms_ = ws->complete ? 0 : rho > 0.0 ? static_cast<int>(std::ceil(std::log(1e-13 * (1.0 - rho)) / std::log(rho))) : 1;
    terms_ = std::clamp(terms_, ws->complete ? 0 : 1, 60);
  }
  bool modal(std::size_t s) const { return modal_[s]; }
  int terms() const { return terms_; }
  Complex z_of(double hz) const {
    const double om = 2.0 * std::numbers::pi * hz;
    return Complex(-om * om, om * model_.alpha) / Complex(1.0, om * model_.beta);
  }

  /// Per case: Phi^T b and the series vectors W_j = (P K^{-1} M)^j P K^{-1} b.
  struct CaseData {
    Eigen::MatrixXd PhiTB;
    std::vector<Eigen::MatrixXd> W;
  };
  CaseData prepare(const Eigen::MatrixXd& B) const {
    CaseData d;
    const Modes& modes = ws_->modes();
    d.PhiTB = modes.shapes.transpose() * B;
    if (terms_ > 0) {
      ModeSolver& solver = ws_->modes_solver();
      auto project = [&](Eigen::MatrixXd Y) {
        Y -= modes.shapes * (modes.shapes.transpose() * (model_.M * Y));
        return Y;
      };
      d.W.push_back(project(solver.solve(B)));
      for (int j = 1; j < terms_; ++j) d.W.push_back(project(solver.solve(model_.M * d.W.back())));
    }
    return d;
  }

  /// X at sample s (modal), and its normwise backward error |A X - B| / (|A| |X| + |B|).
  Eigen::MatrixXcd modal_solve(const CaseData& d, std::size_t s) const {
    const Modes& modes = ws_->modes();
    const double om = 2.0 * std::numbers::pi * freqs_[s];
    const Complex z = z_of(freqs_[s]);
    const Complex scale = 1.0 / Complex(1.0, om * model_.beta);
    const Eigen::VectorXcd inv = (modes.eigenvalues.cast<Complex>().array() + z).inverse().matrix() * scale;
    const Eigen::MatrixXcd A = inv.asDiagonal() * d.PhiTB.cast<Complex>();
    Eigen::MatrixXd Xr = modes.shapes * A.real(), Xi = modes.shapes * A.imag();
    Complex c = scale;
    for (const auto& W : d.W) {
      Xr += c.real() * W;
      Xi += c.imag() * W;
      c *= -z;
    }
    Eigen::MatrixXcd X(Xr.rows(), Xr.cols());
    X.real() = Xr;
    X.imag() = Xi;
    return X;
  }
  double backward_error(const Eigen::MatrixXcd& X, const Eigen::MatrixXd& B, std::size_t s) const {
    const double om = 2.0 * std::numbers::pi * freqs_[s];
    const Complex a(1.0, om * model_.beta), b(-om * om, om * model_.alpha);  // A = a K + b M
    const Eigen::MatrixXd Xr = X.real(), Xi = X.imag();
    const Eigen::MatrixXd KXr = model_.K * Xr, KXi = model_.K * Xi, MXr = model_.M * Xr, MXi = model_.M * Xi;
    const Eigen::MatrixXd Rr = a.real() * KXr - a.imag() * KXi + b.real() * MXr - b.imag() * MXi - B;
    const Eigen::MatrixXd Ri = a.real() * KXi + a.imag() * KXr + b.real() * MXi + b.imag() * MXr;
    const Eigen::MatrixXd absX = X.cwiseAbs();
    const Eigen::MatrixXd bound = std::abs(a) * (model_.K.cwiseAbs() * absX) + std::abs(b) * (model_.M.cwiseAbs() * absX);
    return std::sqrt(Rr.squaredNorm() + Ri.squaredNorm()) / (bound.norm() + B.norm());
  }

 private:
  const StructuralModel& model_;
  ReductionWorkspace::Impl* ws_;
  const std::vector<double>& freqs_;
  std::vector<bool> modal_;
  double lambda_k_ = 0.0;
  int terms_ = 0;
};

/// Largest backward error accepted from the modal solves before falling back to LU.
constexpr double kModalBackwardError = 1e-9;

std::vector<ReductionErrors> errors_impl(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                         const std::vector<ReducedModel>& reduced, const ErrorOptions& options,
                                         ReductionWorkspace::Impl* ws, const ProgressCallback& progress) {
  if (cases.size() != reduced.size()) throw ReductionError("reduction errors: one reduced model per case expected");
  if (options.freq_samples < 1) throw ReductionError("reduction errors: freq_samples must be >= 1");
  const int n = model.n();
  for (std::size_t c = 0; c < cases.size(); ++c) {
    if (cases[c].B_u.rows() != n || reduced[c].n != n || reduced[c].U1.rows() != n ||
        reduced[c].input_weights.size() != cases[c].B_u.cols())
      throw ReductionError("reduction errors: case '" + cases[c].name + "' does not match the model's size");
  }
  const double dt = model.dt;
  // Band: from well below the first resonance (quasi-static) to ten times it, kept below the
  // PMI time step's useful range (0.2 / dt, where the midpoint rule's phase error is ~5%).
  Eigen::VectorXd natural = reduced.front().natural_frequencies_hz;
  if (natural.size() == 0) natural = lowest_modes(model.K, model.M, 1).frequencies_hz();
  const double f1 = natural(0);
  std::vector<ReductionErrors> out(cases.size());
  const double lo = options.band_min_hz > 0.0 ? options.band_min_hz : f1 / 100.0;
  const double hi = options.band_max_hz > 0.0 ? options.band_max_hz : std::min(10.0 * f1, 0.2 / dt);
  if (!(hi > lo)) throw ReductionError("reduction errors: empty frequency band [" + std::to_string(lo) + ", " +
                                       std::to_string(hi) + "] Hz");
  for (auto& e : out) {
    e.band_min_hz = lo;
    e.band_max_hz = hi;
  }

  // Weighted inputs, as in the gramians, so that forces (N) and pressures (Pa) count alike.
  std::vector<Eigen::MatrixXd> Bw(cases.size());
  std::vector<Eigen::MatrixXcd> Brw(cases.size()), CU(cases.size());
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const auto& w = reduced[c].input_weights;
    Bw[c] = cases[c].B_u * w.asDiagonal();
    Eigen::MatrixXd Br(reduced[c].r, cases[c].B_u.cols());
    Br << reduced[c].Br_f, reduced[c].Br_p;
    Brw[c] = (Br * w.asDiagonal()).cast<Complex>();
    CU[c] = apply_output(model, reduced[c].U1).cast<Complex>();
  }

  if (options.frequency) {
    std::optional<PhaseTimer> timer;
    if (ws) timer.emplace(*ws, "frequency response");
    const std::vector<double> freqs = sample_frequencies(lo, hi, options.freq_samples, natural);
    std::vector<double> worst(cases.size(), 0.0), peak(cases.size(), 0.0), at(cases.size(), 0.0);
    FrequencyResponse response(model, ws, freqs, options.direct_frequency_solves);
    // One sample's contribution for case c, given the full model's response X.
    auto accumulate = [&](std::size_t c, std::size_t s, const Eigen::MatrixXcd& X) {
      const double om = 2.0 * std::numbers::pi * freqs[s];
      const Complex iw(0.0, om);
      const ReducedModel& rm = reduced[c];
      const Eigen::MatrixXcd Ar =
          rm.Kr.cast<Complex>() * (1.0 + iw * model.beta) + rm.Mr.cast<Complex>() * (iw * model.alpha - om * om);
      const Eigen::MatrixXcd Xr = Ar.partialPivLu().solve(Brw[c]);
      Eigen::MatrixXcd H = model.all_positions() ? X : Eigen::MatrixXcd(model.C_o.cast<Complex>() * X);
      const double gain = spectral_norm(H);
      H -= CU[c] * Xr;
      const double err = spectral_norm(H);
      peak[c] = std::max(peak[c], gain);
      if (err > worst[c]) {
        worst[c] = err;
        at[c] = freqs[s];
      }
    };
    // Modal solves: case by case (the series vectors are per case).
    std::vector<bool> direct_case(cases.size(), false);
    for (std::size_t c = 0; c < cases.size(); ++c) {
      bool any = false;
      for (std::size_t s = 0; s < freqs.size(); ++s) any = any || response.modal(s);
      if (!any) break;
      if (progress)
        progress("frequency response (modal), case '" + cases[c].name + "'",
                 static_cast<double>(c) / static_cast<double>(cases.size()));
      const auto data = response.prepare(Bw[c]);
      // The backward error is checked at the highest modal sample (where the series converges
      // slowest) and at the lowest (where the modal part dominates).
      std::size_t s_lo = freqs.size(), s_hi = 0;
      for (std::size_t s = 0; s < freqs.size(); ++s)
        if (response.modal(s)) {
          s_lo = std::min(s_lo, s);
          s_hi = s;
        }
      double eta = 0.0;
      for (std::size_t s : {s_lo, s_hi}) eta = std::max(eta, response.backward_error(response.modal_solve(data, s), Bw[c], s));
      out[c].modal_backward_error = eta;
      if (eta > kModalBackwardError) {
        direct_case[c] = true;  // rounding or a missed mode: fall back to LU for this case
        continue;
      }
      for (std::size_t s = 0; s < freqs.size(); ++s)
        if (response.modal(s)) {
          accumulate(c, s, response.modal_solve(data, s));
          ++out[c].modal_samples;
        }
    }
    // Direct solves: one complex sparse LU per sample, shared by the cases that need it.
    const ComplexSparse Kc = model.K.cast<Complex>();
    const ComplexSparse Mc = model.M.cast<Complex>();
    Eigen::SparseLU<ComplexSparse, Eigen::COLAMDOrdering<int>> lu;
    bool analyzed = false;
    for (std::size_t s = 0; s < freqs.size(); ++s) {
      std::vector<std::size_t> need;
      for (std::size_t c = 0; c < cases.size(); ++c)
        if (!response.modal(s) || direct_case[c]) need.push_back(c);
      if (need.empty()) continue;
      if (progress)
        progress("frequency response (sparse LU) " + std::to_string(s + 1) + "/" + std::to_string(freqs.size()),
                 static_cast<double>(s) / static_cast<double>(freqs.size()));
      const double om = 2.0 * std::numbers::pi * freqs[s];
      const Complex iw(0.0, om);
      // s^2 M + s C + K at s = i omega, with C = alpha M + beta K: one pattern for every sample.
      ComplexSparse A = Kc * (1.0 + iw * model.beta) + Mc * (iw * model.alpha - om * om);
      A.makeCompressed();
      if (!analyzed) {
        lu.analyzePattern(A);
        analyzed = true;
      }
      lu.factorize(A);
      if (lu.info() != Eigen::Success)
        throw ReductionError("reduction errors: complex factorization failed at " + std::to_string(freqs[s]) + " Hz");
      for (std::size_t c : need) {
        accumulate(c, s, lu.solve(Bw[c].cast<Complex>()));
        ++out[c].direct_samples;
      }
    }
    for (std::size_t c = 0; c < cases.size(); ++c) {
      out[c].sample_hz = freqs;
      out[c].freq_error_max = peak[c] > 0.0 ? worst[c] / peak[c] : 0.0;
      out[c].freq_error_at_hz = at[c];
    }
  }

  if (options.time) {
    std::optional<PhaseTimer> timer;
    if (ws) timer.emplace(*ws, "time-domain simulation");
    // The simulator's random input scenario (simulate.hpp: Butterworth-filtered noise, faded in
    // from rest) over 5 periods of the first mode, within 0.5 s to 1 s (each step costs one
    // full-order sparse solve per case: docs/reduction.md). Its amplitudes are set so that one
    // force RMS along the most compliant direction and a chamber at full range both give a
    // static output response of unit norm (the input weights): neither kind of input drowns the
    // other in the error.
    RandomInputOptions ro;
    ro.dt = dt;
    ro.duration = options.duration_s > 0.0 ? options.duration_s : std::clamp(5.0 / f1, 0.5, 1.0);
    ro.seed = options.seed;
    const double nyquist = 0.5 / dt;
    if (options.force_cutoff_hz > 0.0) ro.force_cutoff_hz = options.force_cutoff_hz;
    if (options.pressure_cutoff_hz > 0.0) ro.pressure_cutoff_hz = options.pressure_cutoff_hz;
    ro.force_cutoff_hz = std::min(ro.force_cutoff_hz, 0.4 * nyquist);
    ro.pressure_cutoff_hz = std::min(ro.pressure_cutoff_hz, 0.4 * nyquist);
    const std::size_t nc = cases.size();
    std::vector<InputSeries> series;
    std::vector<ReducedDiscreteModel> disc;
    std::vector<Eigen::MatrixXd> CUr;
    for (std::size_t c = 0; c < nc; ++c) {
      const ReducedModel& rm = reduced[c];
      const int q = rm.force_inputs, p = rm.pressure_inputs;
      RandomInputOptions rc = ro;
      rc.seed = options.seed + c;
      rc.force_rms = q > 0 ? rm.input_weights.head(q).minCoeff() : 0.0;
      rc.pressure_max = p > 0 ? rm.input_weights.tail(p).maxCoeff() : 0.0;
      series.push_back(RandomInputs(rc).generate(p));
      disc.push_back(discretize(rm, dt));
      CUr.push_back(apply_output(model, rm.U1));
    }
    // The full-order PMI scheme of MATH.md §2 (the scheme of PmiSimulator, simulate.hpp) for all
    // cases at once: column c of X, V is case c's state, so that one factor of
    // M1 = M/T + C/2 + K T/4 and one multi-column solve per step serve every case (the
    // supernodal solve and the sparse products cost less per column than one case at a time).
    const SparseMatrix C = model.alpha * model.M + model.beta * model.K;
    const SparseMatrix M1 = model.M / dt + C / 2.0 + model.K * (dt / 4.0);
    const SparseMatrix M2 = -model.M / dt + C / 2.0 + model.K * (dt / 4.0);
    std::optional<SparseCholesky> M1f;
    try {
      M1f.emplace(M1, "reduction errors: the PMI matrix M1");
    } catch (const Error& e) {
      throw ReductionError(e.what());
    }
    const auto ncols = static_cast<Eigen::Index>(nc);
    Eigen::MatrixXd Y(model.outputs(), ncols), Yr(model.outputs(), ncols);
    std::vector<Eigen::VectorXd> Z(nc);
    for (std::size_t c = 0; c < nc; ++c) Z[c] = Eigen::VectorXd::Zero(2 * reduced[c].r);
    std::vector<double> num(nc, 0.0), den(nc, 0.0);
    const long steps = series.front().steps();
    // Sample k acts over the step t_k -> t_{k+1} in both models (MATH.md §2, §4).
    auto loads = [&](long k, Eigen::MatrixXd& load) {
      if (progress && k % 100 == 0)
        progress("full-order PMI, " + std::to_string(nc) + " cases, step " + std::to_string(k) + "/" +
                     std::to_string(steps),
                 static_cast<double>(k) / static_cast<double>(steps));
      for (std::size_t c = 0; c < nc; ++c) {
        const ReducedModel& rm = reduced[c];
        const int q = rm.force_inputs, p = rm.pressure_inputs;
        const auto f = series[c].force.col(k).head(q);
        const auto pr = series[c].pressure.col(k);
        auto col = load.col(static_cast<Eigen::Index>(c));
        col.noalias() = cases[c].B_u.leftCols(q) * f;
        if (p > 0) col.noalias() += cases[c].B_u.rightCols(p) * pr;
        Z[c] = (disc[c].A1 * Z[c] + disc[c].Af * f + disc[c].Ap * pr).eval();
      }
    };
    auto observe = [&](const Eigen::MatrixXd& X) {
      if (model.all_positions()) Y = X;
      else Y.noalias() = model.C_o * X;
      for (std::size_t c = 0; c < nc; ++c) {
        const auto ci = static_cast<Eigen::Index>(c);
        Yr.col(ci).noalias() = CUr[c] * Z[c].tail(reduced[c].r);
        num[c] += (Y.col(ci) - Yr.col(ci)).squaredNorm();
        den[c] += Y.col(ci).squaredNorm();
      }
    };
    // Row-major states pay off from a few columns on (the sparse products stream K and M2 once
    // for all of them); for one column Eigen's column-major product is the fast one.
    using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    bool finite = true;
    if (nc >= 4) finite = full_pmi<RowMatrix>(M2, model.K, *M1f, dt, steps, static_cast<int>(nc), loads, observe);
    else finite = full_pmi<Eigen::MatrixXd>(M2, model.K, *M1f, dt, steps, static_cast<int>(nc), loads, observe);
    if (!finite) throw ReductionError("reduction errors: full-order PMI simulation diverged");
    for (std::size_t c = 0; c < nc; ++c) {
      out[c].time_steps = static_cast<int>(steps);
      out[c].time_error_rel_rms = den[c] > 0.0 ? std::sqrt(num[c] / den[c]) : 0.0;
    }
  }
  return out;
}

}  // namespace

std::vector<ReductionErrors> reduction_errors(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                              const std::vector<ReducedModel>& reduced,
                                              const ErrorOptions& options, const ProgressCallback& progress) {
  return errors_impl(model, cases, reduced, options, nullptr, progress);
}

std::vector<ReductionErrors> reduction_errors(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                              const std::vector<ReducedModel>& reduced,
                                              const ErrorOptions& options, ReductionWorkspace& workspace,
                                              const ProgressCallback& progress) {
  if (&workspace.impl().model != &model) throw ReductionError("reduction errors: the workspace was made for another model");
  return errors_impl(model, cases, reduced, options, &workspace.impl(), progress);
}

}  // namespace proprio::codegen
