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
#include <string>

#include "proprio/codegen/modes.hpp"
#include "proprio/codegen/simulate.hpp"
#include "reduce_detail.hpp"

namespace proprio::codegen {

using reduce_detail::apply_output;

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

}  // namespace

std::vector<ReductionErrors> reduction_errors(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                              const std::vector<ReducedModel>& reduced,
                                              const ErrorOptions& options, const ProgressCallback& progress) {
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
  std::vector<Eigen::MatrixXcd> Bw(cases.size()), Brw(cases.size()), CU(cases.size());
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const auto& w = reduced[c].input_weights;
    Bw[c] = (cases[c].B_u * w.asDiagonal()).cast<Complex>();
    Eigen::MatrixXd Br(reduced[c].r, cases[c].B_u.cols());
    Br << reduced[c].Br_f, reduced[c].Br_p;
    Brw[c] = (Br * w.asDiagonal()).cast<Complex>();
    CU[c] = apply_output(model, reduced[c].U1).cast<Complex>();
  }

  if (options.frequency) {
    const std::vector<double> freqs = sample_frequencies(lo, hi, options.freq_samples, natural);
    std::vector<double> worst(cases.size(), 0.0), peak(cases.size(), 0.0), at(cases.size(), 0.0);
    const ComplexSparse Kc = model.K.cast<Complex>();
    const ComplexSparse Mc = model.M.cast<Complex>();
    Eigen::SparseLU<ComplexSparse, Eigen::COLAMDOrdering<int>> lu;
    bool analyzed = false;
    for (std::size_t s = 0; s < freqs.size(); ++s) {
      if (progress)
        progress("frequency response " + std::to_string(s + 1) + "/" + std::to_string(freqs.size()),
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
      for (std::size_t c = 0; c < cases.size(); ++c) {
        const Eigen::MatrixXcd X = lu.solve(Bw[c]);
        const ReducedModel& rm = reduced[c];
        const Eigen::MatrixXcd Ar = rm.Kr.cast<Complex>() * (1.0 + iw * model.beta) +
                                    rm.Mr.cast<Complex>() * (iw * model.alpha - om * om);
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
      }
    }
    for (std::size_t c = 0; c < cases.size(); ++c) {
      out[c].sample_hz = freqs;
      out[c].freq_error_max = peak[c] > 0.0 ? worst[c] / peak[c] : 0.0;
      out[c].freq_error_at_hz = at[c];
    }
  }

  if (options.time) {
    // The simulator's random input scenario (simulate.hpp: Butterworth-filtered noise, faded in
    // from rest), long enough for 5 periods of the first mode (0.5 s to 4 s). Its amplitudes are
    // set so that one force RMS along the most compliant direction and a chamber at full range
    // both give a static output response of unit norm (the input weights): neither kind of input
    // drowns the other in the error.
    RandomInputOptions ro;
    ro.dt = dt;
    ro.duration = options.duration_s > 0.0 ? options.duration_s : std::clamp(5.0 / f1, 0.5, 4.0);
    ro.seed = options.seed;
    const double nyquist = 0.5 / dt;
    if (options.force_cutoff_hz > 0.0) ro.force_cutoff_hz = options.force_cutoff_hz;
    if (options.pressure_cutoff_hz > 0.0) ro.pressure_cutoff_hz = options.pressure_cutoff_hz;
    ro.force_cutoff_hz = std::min(ro.force_cutoff_hz, 0.4 * nyquist);
    ro.pressure_cutoff_hz = std::min(ro.pressure_cutoff_hz, 0.4 * nyquist);
    const SparseMatrix C = model.alpha * model.M + model.beta * model.K;
    PmiSimulator sim(model.M, C, model.K, dt);
    Eigen::VectorXd load(n);
    for (std::size_t c = 0; c < cases.size(); ++c) {
      const ReducedModel& rm = reduced[c];
      const int q = rm.force_inputs, p = rm.pressure_inputs;
      if (progress)
        progress("full-order PMI, case '" + rm.name + "'", static_cast<double>(c) / static_cast<double>(cases.size()));
      RandomInputOptions rc = ro;
      rc.seed = options.seed + c;
      rc.force_rms = q > 0 ? rm.input_weights.head(q).minCoeff() : 0.0;
      rc.pressure_max = p > 0 ? rm.input_weights.tail(p).maxCoeff() : 0.0;
      const InputSeries series = RandomInputs(rc).generate(p);
      const ReducedDiscreteModel d = discretize(rm, dt);
      const Eigen::MatrixXd CU = apply_output(model, rm.U1);
      Eigen::VectorXd Z = Eigen::VectorXd::Zero(2 * rm.r);
      sim.reset();
      double num = 0.0, den = 0.0;
      Eigen::VectorXd u(q + p);
      const long steps = series.steps();
      for (long k = 0; k < steps; ++k) {
        // Sample k acts over the step t_k -> t_{k+1} in both models (MATH.md §2, §4).
        u.head(q) = series.force.col(k).head(q);
        u.tail(p) = series.pressure.col(k);
        load.noalias() = cases[c].B_u * u;
        sim.step_load(load);
        Z = (d.A1 * Z + d.Af * u.head(q) + d.Ap * u.tail(p)).eval();
        const Eigen::VectorXd y = model.all_positions() ? sim.x() : Eigen::VectorXd(model.C_o * sim.x());
        num += (y - CU * Z.tail(rm.r)).squaredNorm();
        den += y.squaredNorm();
      }
      if (!sim.x().allFinite()) throw ReductionError("reduction errors: full-order PMI simulation diverged");
      out[c].time_steps = static_cast<int>(steps);
      out[c].time_error_rel_rms = den > 0.0 ? std::sqrt(num / den) : 0.0;
    }
  }
  return out;
}

}  // namespace proprio::codegen
