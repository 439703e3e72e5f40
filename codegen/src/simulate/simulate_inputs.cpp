// Random band-limited contact forces and chamber pressures (algorithm documented on
// RandomInputOptions in simulate.hpp and in docs/simulate-output.md), and the automatic force
// amplitude.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/simulate.hpp"
#include "proprio/codegen/vtu.hpp"

namespace proprio::codegen {

namespace {

/// Standard normals by Box-Muller from std::mt19937_64, whose output sequence the C++ standard
/// fixes (unlike std::normal_distribution's algorithm), so a seed gives the same series on any
/// platform.
class NormalStream {
 public:
  explicit NormalStream(std::uint64_t seed) : engine_(seed) {}
  double next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // in (0, 1]: log(u1) finite
    const double u2 = uniform();
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 2.0 * std::numbers::pi * u2;
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
  }

 private:
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// Direct form I state of one Butterworth2 channel.
struct FilterState {
  double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
  double apply(const Butterworth2& f, double x) {
    const double y = f.b0 * x + f.b1 * x1 + f.b2 * x2 - f.a1 * y1 - f.a2 * y2;
    x2 = x1;
    x1 = x;
    y2 = y1;
    y1 = y;
    return y;
  }
};

/// One channel through a cascade of sections.
struct CascadeState {
  std::vector<FilterState> sections;
  explicit CascadeState(const ButterworthLowpass& f) : sections(f.sections.size()) {}
  double apply(const ButterworthLowpass& f, double x) {
    for (std::size_t i = 0; i < sections.size(); ++i) x = sections[i].apply(f.sections[i], x);
    return x;
  }
};

/// Direct form II state space of one section: s_{k+1} = A s_k + B x_k, y_k = C s_k + D x_k.
struct SectionStateSpace {
  Eigen::Matrix2d A;
  Eigen::Vector2d B;
  Eigen::RowVector2d C;
  double D;
  explicit SectionStateSpace(const Butterworth2& f)
      : B(1.0, 0.0), C(f.b1 - f.b0 * f.a1, f.b2 - f.b0 * f.a2), D(f.b0) {
    A << -f.a1, -f.a2, 1.0, 0.0;
  }
};

/// Output variance D^2 + C P C^T for unit white input, P = A P A^T + B B^T solved exactly as
/// (I - A (x) A) vec P = vec(B B^T).
double stationary_output_variance(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, const Eigen::RowVectorXd& C,
                                  double D) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXd kron(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) kron.block(n * i, n * j, n, n) = A(i, j) * A;
  const Eigen::MatrixXd BB = B * B.transpose();
  const Eigen::VectorXd vec_p = (Eigen::MatrixXd::Identity(n * n, n * n) - kron)
                                    .partialPivLu()
                                    .solve(Eigen::Map<const Eigen::VectorXd>(BB.data(), n * n));
  const Eigen::Map<const Eigen::MatrixXd> P(vec_p.data(), n, n);
  return D * D + (C * P * C.transpose())(0, 0);
}

/// Raised-cosine ramp from 0 (s = 0) to 1 (s >= width); 1 everywhere for width 0.
double raised_cosine(double s, double width) {
  if (width <= 0.0 || s >= width) return 1.0;
  if (s <= 0.0) return 0.0;
  return 0.5 * (1.0 - std::cos(std::numbers::pi * s / width));
}

/// The forces' filter: the low-pass, or the band-pass with a high-pass frequency.
ButterworthLowpass force_filter(const RandomInputOptions& o) {
  if (o.force_highpass_hz > 0.0)
    return ButterworthLowpass::band(o.force_filter_order, o.force_highpass_hz, o.force_cutoff_hz, 1.0 / o.dt);
  return ButterworthLowpass::design(o.force_filter_order, o.force_cutoff_hz, 1.0 / o.dt);
}

void require(bool ok, const std::string& what) {
  if (!ok) throw Error("random inputs: " + what);
}

}  // namespace

Butterworth2 Butterworth2::lowpass(double cutoff_hz, double sample_hz, double damping) {
  if (!(sample_hz > 0.0) || !(cutoff_hz > 0.0) || !(cutoff_hz < 0.5 * sample_hz))
    throw Error("Butterworth low-pass: the cutoff must lie in (0, " +
                std::to_string(0.5 * sample_hz) + ") Hz (half the sample rate), got " +
                std::to_string(cutoff_hz) + " Hz");
  if (!(damping > 0.0)) throw Error("Butterworth low-pass: the section damping must be positive");
  // Analog prototype 1 / (s^2 + damping s + 1) at the pre-warped cutoff, bilinear transform.
  const double k = std::tan(std::numbers::pi * cutoff_hz / sample_hz);
  const double norm = 1.0 / (1.0 + damping * k + k * k);
  Butterworth2 f;
  f.b0 = k * k * norm;
  f.b1 = 2.0 * f.b0;
  f.b2 = f.b0;
  f.a1 = 2.0 * (k * k - 1.0) * norm;
  f.a2 = (1.0 - damping * k + k * k) * norm;
  return f;
}

Butterworth2 Butterworth2::highpass(double cutoff_hz, double sample_hz, double damping) {
  // The low-pass's denominator; the numerator s^2 maps to (1 - z^-1)^2 / k^2.
  Butterworth2 f = lowpass(cutoff_hz, sample_hz, damping);
  const double k = std::tan(std::numbers::pi * cutoff_hz / sample_hz);
  f.b0 = f.b0 / (k * k);
  f.b1 = -2.0 * f.b0;
  f.b2 = f.b0;
  return f;
}

double Butterworth2::noise_gain() const {
  // State s_k = [w_{k-1}, w_{k-2}] of direct form II.
  const SectionStateSpace ss(*this);
  return stationary_output_variance(ss.A, ss.B, ss.C, ss.D);
}

ButterworthLowpass ButterworthLowpass::design(int order, double cutoff_hz, double sample_hz) {
  if (order < 2 || order > 8 || order % 2 != 0)
    throw Error("Butterworth low-pass: the order must be 2, 4, 6 or 8, got " + std::to_string(order));
  ButterworthLowpass f;
  for (int k = 1; k <= order / 2; ++k)
    f.sections.push_back(Butterworth2::lowpass(
        cutoff_hz, sample_hz, 2.0 * std::sin((2.0 * k - 1.0) * std::numbers::pi / (2.0 * order))));
  return f;
}

ButterworthLowpass ButterworthLowpass::band(int order, double highpass_hz, double cutoff_hz, double sample_hz) {
  if (!(highpass_hz > 0.0 && highpass_hz < cutoff_hz))
    throw Error("Butterworth band-pass: the high-pass frequency must lie in (0, " + std::to_string(cutoff_hz) +
                ") Hz (below the low-pass cutoff), got " + std::to_string(highpass_hz) + " Hz");
  ButterworthLowpass f = design(order, cutoff_hz, sample_hz);
  for (int k = 1; k <= order / 2; ++k)
    f.sections.push_back(Butterworth2::highpass(
        highpass_hz, sample_hz, 2.0 * std::sin((2.0 * k - 1.0) * std::numbers::pi / (2.0 * order))));
  return f;
}

double ButterworthLowpass::noise_gain() const {
  // Cascade state space: section i's input is section i-1's output y_{i-1} = C_{i-1} s_{i-1} +
  // D_{i-1} u_{i-1}, so A is block lower triangular.
  const Eigen::Index n = 2 * static_cast<Eigen::Index>(sections.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd B = Eigen::VectorXd::Zero(n);
  Eigen::RowVectorXd C = Eigen::RowVectorXd::Zero(n);  // output of the cascade so far, on the state
  double D = 1.0;                                      // and on the input
  for (std::size_t i = 0; i < sections.size(); ++i) {
    const SectionStateSpace ss(sections[i]);
    const Eigen::Index o = 2 * static_cast<Eigen::Index>(i);
    // s_i' = A_i s_i + B_i (C s + D x)
    A.block(o, 0, 2, n) += ss.B * C;
    A.block<2, 2>(o, o) += ss.A;
    B.segment<2>(o) = ss.B * D;
    // y_i = C_i s_i + D_i (C s + D x)
    Eigen::RowVectorXd Cn = ss.D * C;
    Cn.segment<2>(o) += ss.C;
    C = Cn;
    D *= ss.D;
  }
  return stationary_output_variance(A, B, C, D);
}

RandomInputs::RandomInputs(RandomInputOptions options) : options_(std::move(options)) {
  const RandomInputOptions& o = options_;
  require(o.duration > 0.0 && std::isfinite(o.duration),
          "duration must be positive, got " + std::to_string(o.duration) + " s");
  require(o.dt > 0.0 && std::isfinite(o.dt),
          "the time step must be positive, got " + std::to_string(o.dt) + " s");
  require(o.duration / o.dt <= 1e8, "duration / dt = " + std::to_string(o.duration / o.dt) +
                                        " samples; more than 10^8 is not supported");
  require(o.force_rms >= 0.0 && std::isfinite(o.force_rms),
          "force RMS must be >= 0, got " + std::to_string(o.force_rms) + " N");
  require(o.force_peak >= 0.0, "force peak must be >= 0, got " + std::to_string(o.force_peak));
  require(o.force_highpass_hz >= 0.0 && std::isfinite(o.force_highpass_hz),
          "force high-pass frequency must be >= 0, got " + std::to_string(o.force_highpass_hz) + " Hz");
  require(o.pressure_max >= 0.0 && std::isfinite(o.pressure_max),
          "maximum pressure must be >= 0, got " + std::to_string(o.pressure_max) + " Pa");
  require(o.ramp >= 0.0, "ramp must be >= 0, got " + std::to_string(o.ramp) + " s");
  require(o.pressure_ramp >= 0.0 && std::isfinite(o.pressure_ramp),
          "pressure ramp must be >= 0, got " + std::to_string(o.pressure_ramp) + " s");
  require(o.warmup >= 0.0 && o.warmup / o.dt <= 1e8, "warm-up must lie in [0, 10^8 dt], got " + std::to_string(o.warmup) + " s");
  require(o.switch_period >= 0.0,
          "switch period must be >= 0, got " + std::to_string(o.switch_period) + " s");
  require(o.switch_taper >= 0.0 && (o.switch_period == 0.0 || 2.0 * o.switch_taper <= o.switch_period),
          "switch taper must lie in [0, switch_period / 2], got " + std::to_string(o.switch_taper) + " s");
  for (int c : o.contact_schedule)
    require(c >= -1, "contact schedule entry " + std::to_string(c) + " (cases are >= 0, -1 = none)");
  // Validates both cutoffs against the sample rate now, not at generate().
  (void)force_filter(o);
  require(o.force_mean.allFinite(), "force mean must be finite");
  (void)Butterworth2::lowpass(o.pressure_cutoff_hz, 1.0 / o.dt);
}

InputSeries RandomInputs::generate(int chamber_count) const {
  const RandomInputOptions& o = options_;
  require(chamber_count >= 0, "negative chamber count");
  const long steps = std::max(1L, std::lround(o.duration / o.dt));
  const Eigen::Index samples = steps + 1;
  const double fs = 1.0 / o.dt;
  const ButterworthLowpass force_filter = codegen::force_filter(o);
  const Butterworth2 pressure_filter = Butterworth2::lowpass(o.pressure_cutoff_hz, fs);
  const double force_scale = o.force_rms / std::sqrt(force_filter.noise_gain());
  const double pressure_scale = 1.0 / std::sqrt(pressure_filter.noise_gain());
  const std::vector<int> schedule = o.contact_schedule.empty() ? std::vector<int>{0}
                                                               : o.contact_schedule;
  const bool moving = o.switch_period > 0.0;

  InputSeries s;
  s.dt = o.dt;
  s.force.resize(3, samples);
  s.pressure.resize(chamber_count, samples);
  s.contact.resize(static_cast<std::size_t>(samples));
  NormalStream normal(o.seed);
  std::vector<CascadeState> force_state(3, CascadeState(force_filter));
  std::vector<FilterState> pressure_state(static_cast<std::size_t>(chamber_count));

  for (long k = std::lround(o.warmup / o.dt); k > 0; --k) {  // warm-up: outputs dropped
    for (auto& f : force_state) f.apply(force_filter, normal.next());
    for (auto& f : pressure_state) f.apply(pressure_filter, normal.next());
  }
  for (Eigen::Index k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * o.dt;
    const double fade_in = raised_cosine(t, o.ramp);
    double force_envelope = fade_in;
    std::size_t dwell = 0;
    if (moving) {
      // Dwell index; the 1e-9 absorbs the rounding of k * dt so that a switch falls on the
      // sample whose nominal time is a multiple of the period.
      const double phase = t / o.switch_period;
      const double index = std::floor(phase + 1e-9);
      const double local = std::max(0.0, (phase - index) * o.switch_period);  // since the switch
      force_envelope *= raised_cosine(local, o.switch_taper) *
                        raised_cosine(o.switch_period - local, o.switch_taper);
      dwell = static_cast<std::size_t>(index) % schedule.size();
    }
    s.contact[static_cast<std::size_t>(k)] = schedule[dwell];
    for (int c = 0; c < 3; ++c) {
      double f = force_envelope * (o.force_mean(c) + force_scale * force_state[static_cast<std::size_t>(c)].apply(
                                                                     force_filter, normal.next()));
      if (o.force_peak > 0.0) f = std::clamp(f, -o.force_peak, o.force_peak);
      s.force(c, k) = f;
    }
    for (int c = 0; c < chamber_count; ++c) {
      const double y =
          pressure_scale * pressure_state[static_cast<std::size_t>(c)].apply(pressure_filter,
                                                                              normal.next());
      s.pressure(c, k) = o.pressure_ramp > 0.0 ? o.pressure_max * raised_cosine(t, o.pressure_ramp)
                                               : fade_in * std::clamp(o.pressure_max * (0.5 + y / 6.0), 0.0, o.pressure_max);
    }
  }
  return s;
}

double auto_force_rms(const FemModel& model, const std::vector<int>& cases,
                      double displacement_fraction) {
  if (!(displacement_fraction > 0.0))
    throw Error("automatic force amplitude: the displacement fraction must be positive, got " +
                std::to_string(displacement_fraction));
  std::vector<int> used;
  for (int c : cases) {
    if (c < -1 || c >= static_cast<int>(model.contacts.size()))
      throw ModelError("contact case " + std::to_string(c) + " does not exist (the model has " +
                       std::to_string(model.contacts.size()) + ")");
    if (c >= 0 && std::find(used.begin(), used.end(), c) == used.end()) used.push_back(c);
  }
  if (used.empty()) return 0.0;
  const std::shared_ptr<const SparseCholesky> K = model.K_factor();
  // Largest nodal displacement per newton over the cases and the three force directions.
  double compliance = 0.0;
  for (int c : used) {
    const Eigen::MatrixXd loads = Eigen::MatrixXd(model.contacts[static_cast<std::size_t>(c)].A_e);
    const Eigen::MatrixXd x = K->solve(loads);
    for (int d = 0; d < 3; ++d)
      compliance = std::max(compliance,
                            nodal_displacement(model, x.col(d)).colwise().norm().maxCoeff());
  }
  if (!(compliance > 0.0))
    throw ModelError("automatic force amplitude: the contact cases move no node");
  const Eigen::Vector3d extent =
      model.mesh.nodes.rowwise().maxCoeff() - model.mesh.nodes.rowwise().minCoeff();
  return displacement_fraction * extent.norm() / compliance;
}

}  // namespace proprio::codegen
