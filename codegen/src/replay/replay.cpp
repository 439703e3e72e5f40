// Replay of a sensor log through the online estimator of one contact case or of the moving
// contact (replay.hpp, docs/replay.md). The offline library's one translation unit instantiating
// the run-time-sized estimators (AugmentedKalman, StaticLeastSquares, the moving contact's).
#include "proprio/codegen/replay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <istream>
#include <ostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "io/number_text.hpp"
#include "proprio/codegen/plot.hpp"
#include "proprio/codegen/registration.hpp"
#include "proprio/codegen/runtime_model.hpp"
#include "proprio/codegen/vtu.hpp"
#include "proprio/dynamic.hpp"
#include "proprio/strategies/augmented_kalman.hpp"
#include "proprio/strategies/static_least_squares.hpp"
#include "recordings/cells.hpp"

namespace proprio::codegen {

// ---- raw IMU -> y ------------------------------------------------------------------------------

ImuLogFrontEnd::ImuLogFrontEnd(const std::vector<ImuPlate>& plates, bool rates, ImuFilterOptions filter)
    : trackers_(plates.size()),
      last_t_(plates.size(), std::numeric_limits<double>::quiet_NaN()),
      measurements_(plates.size()),
      filter_(filter),
      layout_{static_cast<int>(plates.size()), rates},
      y_(Eigen::VectorXd::Zero(layout_.rows())) {
  for (const ImuPlate& p : plates) plates_.push_back(proprio::ImuPlate{p.p_ij, p.p_jk});
}

void ImuLogFrontEnd::set_rest(const SensorLog& rest, const std::string& source) {
  if (rest.accel.rows() != 3 * imus()) throw Error("replay: the rest record has another number of IMUs");
  rest_.clear();
  const Eigen::VectorXd mean = rest_mean(rest.accel);
  for (int i = 0; i < imus(); ++i) {
    ImuAttitudeFilter f;
    if (!mean.segment<3>(3 * i).allFinite() || f.init_from_accel(mean.segment<3>(3 * i), 0.0, filter_) != Status::ok)
      throw RecordingError(source + ": IMU `" + rest.imus[static_cast<std::size_t>(i)] +
                           "` has no sample with a nonzero accelerometer reading, so no rest orientation");
    rest_.push_back(f.orientation());
  }
}

const Eigen::VectorXd& ImuLogFrontEnd::measure(double t, const Eigen::Ref<const Eigen::VectorXd>& accel,
                                               const Eigen::Ref<const Eigen::VectorXd>& gyro) {
  const int m = imus();
  if (accel.size() != 3 * m || gyro.size() != 3 * m)
    throw Error("replay: a sample has " + std::to_string(accel.size() / 3) + " IMUs, the robot " + std::to_string(m));
  for (int i = 0; i < m; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    ImuMeasurement& out = measurements_[ui];
    const RawImuSample s{accel.segment<3>(3 * i), gyro.segment<3>(3 * i)};
    out.valid = false;
    if (!s.accel.allFinite() || !s.gyro.allFinite()) continue;  // missing: masked, the filter waits
    if (std::isnan(last_t_[ui])) {
      // the IMU's first complete sample: its tilt from the accelerometer, which is the rest
      // orientation too unless a rest record gave that
      ImuAttitudeFilter now;
      if (now.init_from_accel(s.accel, 0.0, filter_) != Status::ok) continue;  // zero specific force
      const Status st = rest_.empty() ? trackers_[ui].init(plates_[ui], now.orientation(), filter_)
                                      : trackers_[ui].init(plates_[ui], rest_[ui], now.orientation(), filter_);
      if (st != Status::ok) throw Error("replay: IMU " + std::to_string(i) + " has an invalid plate");
      trackers_[ui].measurement(s.gyro, out);
    } else if (trackers_[ui].update(s, t - last_t_[ui], out) != Status::ok) {
      out.valid = false;
      continue;
    }
    last_t_[ui] = t;
  }
  mask_ = ImuMask{};
  for (int i = 0; i < m; ++i) {
    const ImuMeasurement& s = measurements_[static_cast<std::size_t>(i)];
    if (!s.valid) mask_ = mask_.with_missing(i);
    y_.segment<6>(layout_.displacement_row(i)) = s.valid ? s.displacement : Eigen::Matrix<double, 6, 1>::Zero();
    if (layout_.rates) y_.segment<6>(layout_.velocity_row(i)) = s.valid ? s.velocity : Eigen::Matrix<double, 6, 1>::Zero();
  }
  return y_;
}

// ---- one case --------------------------------------------------------------------------------

namespace {

// Case `index`'s noise: the generator's default with `extra`'s terms (ReplayNoiseOptions).
DynamicNoise replay_noise(const GeneratedRobot& g, std::size_t index, const ReplayNoiseOptions& extra) {
  DynamicNoise n = runtime_default_noise(g, index);
  const GeneratedCase& c = g.cases[index];
  if (extra.model_error && n.add_model_error(c.model_error_R) != Status::ok)
    throw Error("replay: the model error of case `" + c.model.name + "` gives an invalid R (" + to_string(n.status()) + ")");
  if (!(extra.pressure_noise_pa >= 0.0) || !std::isfinite(extra.pressure_noise_pa))
    throw Error("--pressure-noise: the pressure readings' sigma must be a finite number >= 0 (Pa)");
  if (!(extra.heading_drift_rad >= 0.0) || !std::isfinite(extra.heading_drift_rad))
    throw Error("--heading-drift: the heading drift's sigma must be a finite number >= 0 (rad)");
  if (extra.heading_drift_rad > 0.0) {
    const Eigen::Vector3d gravity = g.robot.gravity ? *g.robot.gravity : Eigen::Vector3d(0.0, 0.0, -9.80665);
    const MeasurementLayout layout{static_cast<int>(g.plates.size()), g.rates};
    Eigen::MatrixXd R = n.R();
    for (int i = 0; i < layout.imus; ++i) {
      const codegen::ImuPlate& p = g.plates[static_cast<std::size_t>(i)];
      Eigen::Matrix<double, 6, 6> C;
      if (heading_drift_covariance(proprio::ImuPlate{p.p_ij, p.p_jk}, gravity, extra.heading_drift_rad, C) != Status::ok)
        throw Error("replay: the heading-drift term of IMU " + std::to_string(i) + " is invalid");
      R.block<6, 6>(layout.displacement_row(i), layout.displacement_row(i)) += C;
    }
    n = DynamicNoise::make(R, n.Qz(), n.Cf());
    if (!n.valid()) throw Error("replay: the heading-drift term of case `" + c.model.name + "` gives an invalid R");
  }
  if (extra.pressure_noise_pa > 0.0) {
    const Eigen::MatrixXd Ap = runtime_model(g, index).Ap;
    const Eigen::MatrixXd Qz = n.Qz() + extra.pressure_noise_pa * extra.pressure_noise_pa * Ap * Ap.transpose();
    n = DynamicNoise::make(n.R(), Qz, n.Cf());
    if (!n.valid()) throw Error("replay: the pressure-noise term of case `" + c.model.name + "` gives an invalid Q_z");
  }
  return n;
}

// World up is the opposite of the robot file's gravity (docs/robot-file.md, "gravity").
ImuFilterOptions with_up(const GeneratedRobot& robot, ImuFilterOptions filter) {
  if (robot.robot.gravity) filter.up = -robot.robot.gravity->normalized();
  return filter;
}

void refuse_placed_imus(const GeneratedRobot& robot) {
  if (robot.robot.sensors.imus.size() != robot.plates.size())
    throw Error("replay: robot `" + robot.robot.name + "` places its IMUs (sensors.place); the sensor log names them, so "
                "give their sites in sensors.imus (docs/robot-file.md)");
}

}  // namespace

Eigen::MatrixXd applied_pressures(const SensorLog& log) {
  const Eigen::Index n = static_cast<Eigen::Index>(log.samples());
  Eigen::MatrixXd read = log.pressure;
  for (Eigen::Index c = 0; c < read.rows(); ++c)
    fill_missing_samples(log.t, read.row(c), "the sensor log's column '" + log.chambers[static_cast<std::size_t>(c)] + ".p'");
  Eigen::MatrixXd applied = Eigen::MatrixXd::Zero(read.rows(), n);
  if (n > 1) applied.rightCols(n - 1) = read.leftCols(n - 1);
  return applied;
}

struct CaseReplay::Impl {
  using Kalman = DynamicEstimator<strategies::AugmentedKalman>;
  using LeastSquares = DynamicEstimator<strategies::StaticLeastSquares>;
  Impl(const GeneratedRobot& g, std::size_t index, ReplayStrategy strategy, ImuFilterOptions filter, const ReplayNoiseOptions& noise)
      : front(g.plates, g.rates, filter),
        force_basis(g.cases[index].force_basis),
        U1(g.cases[index].model.U1),
        pressure(Eigen::VectorXd::Zero(g.cases[index].model.pressure_inputs)) {
    if (strategy == ReplayStrategy::StaticLeastSquares) {
      StaticLeastSquaresOptions o;
      o.lambda = g.cases[index].lambda;  // the generated static gain's (docs/codegen.md)
      o.compute_likelihood = true;       // the quasi-static residual, reported as the NIS
      least_squares = std::make_unique<LeastSquares>(runtime_model(g, index), runtime_sensors(g, index), replay_noise(g, index, noise), o);
    } else {
      kalman = std::make_unique<Kalman>(runtime_model(g, index), runtime_sensors(g, index), replay_noise(g, index, noise));
    }
  }
  // One of the two, as chosen; `f` gets the estimator.
  template <class F>
  decltype(auto) visit(F&& f) {
    return kalman ? f(*kalman) : f(*least_squares);
  }
  std::unique_ptr<Kalman> kalman;
  std::unique_ptr<LeastSquares> least_squares;
  ImuLogFrontEnd front;
  Eigen::MatrixXd force_basis, U1;
  Eigen::VectorXd pressure;  ///< applied over the last interval, held over a missing one
  ReplayStep last;
};

ReplayStrategy parse_replay_strategy(const std::string& text) {
  if (text == "AugmentedKalman") return ReplayStrategy::AugmentedKalman;
  if (text == "StaticLeastSquares") return ReplayStrategy::StaticLeastSquares;
  throw Error("--strategy: `" + text + "` is not a replay strategy (AugmentedKalman, StaticLeastSquares)");
}

namespace {

// The index of contact case `name` among the robot file's (the generated cases' order).
std::size_t index_of_case(const RobotSpec& robot, const std::string& name) {
  std::string names;
  for (std::size_t i = 0; i < robot.contacts.size(); ++i) {
    if (robot.contacts[i].name == name) return i;
    names += (i ? ", " : "") + robot.contacts[i].name;
  }
  throw Error("--case: `" + name + "` is not a contact case of robot `" + robot.name + "` (" + names + ")");
}

}  // namespace

CaseReplay::CaseReplay(const GeneratedRobot& robot, const std::string& contact_case, ReplayStrategy strategy,
                       ImuFilterOptions filter, ReplayNoiseOptions noise)
    : name_(contact_case), index_(index_of_case(robot.robot, contact_case)) {
  if (index_ >= robot.cases.size() || robot.cases[index_].model.name != contact_case)
    throw Error("internal: the generated cases of robot `" + robot.robot.name + "` are not the robot file's");
  refuse_placed_imus(robot);
  const bool chambers = robot.cases[index_].model.pressure_inputs > 0;
  if (strategy == ReplayStrategy::automatic) strategy = chambers ? ReplayStrategy::AugmentedKalman : ReplayStrategy::StaticLeastSquares;
  if (strategy == ReplayStrategy::StaticLeastSquares && chambers)
    throw Error("--strategy StaticLeastSquares: case `" + contact_case + "` has pressure chambers, which it cannot take (MATH.md §5); "
                "use AugmentedKalman");
  impl_ = std::make_unique<Impl>(robot, index_, strategy, with_up(robot, filter), noise);
  const Status st = impl_->visit([](auto& e) { return e.status(); });
  if (st != Status::ok)
    throw Error("replay: the estimator of case `" + contact_case + "` refuses the generated model (" + to_string(st) + ")");
}

ReplayStrategy CaseReplay::strategy() const {
  return impl_->kalman ? ReplayStrategy::AugmentedKalman : ReplayStrategy::StaticLeastSquares;
}

CaseReplay::~CaseReplay() = default;

const ReplayStep& CaseReplay::step(double t, const Eigen::Ref<const Eigen::VectorXd>& accel,
                                   const Eigen::Ref<const Eigen::VectorXd>& gyro, const Eigen::Ref<const Eigen::VectorXd>& applied) {
  Impl& s = *impl_;
  if (applied.size() != s.pressure.size())
    throw Error("replay: a sample has " + std::to_string(applied.size()) + " pressures, the case " + std::to_string(s.pressure.size()));
  for (Eigen::Index c = 0; c < applied.size(); ++c)
    if (std::isfinite(applied(c))) s.pressure(c) = applied(c);
  const Eigen::VectorXd& y = s.front.measure(t, accel, gyro);
  s.last.t = t;
  s.last.contact_case = index_;
  if (s.kalman) {
    s.last.status = s.kalman->step(y, s.pressure, s.front.mask());
    s.last.nis = s.kalman->core().last_nis();
  } else {
    s.last.status = s.least_squares->step(y, s.front.mask());
    s.last.nis = -2.0 * s.least_squares->last_log_likelihood();
  }
  s.last.force = s.force_basis * s.visit([](auto& e) { return Eigen::VectorXd(e.force()); });
  return s.last;
}

void CaseReplay::set_rest(const SensorLog& rest, const std::string& source) { impl_->front.set_rest(rest, source); }

Eigen::VectorXd CaseReplay::xi() const { return impl_->visit([](auto& e) { return Eigen::VectorXd(e.xi()); }); }
int CaseReplay::r() const { return static_cast<int>(impl_->U1.cols()); }
const Eigen::MatrixXd& CaseReplay::U1() const { return impl_->U1; }

// ---- the moving contact ------------------------------------------------------------------------

MovingContactOptions replay_moving_options(const GeneratedRobot& robot, double force_scale_n) {
  double s = force_scale_n;
  if (!(s > 0.0)) {
    s = 0.0;
    for (const GeneratedCase& c : robot.cases) s += c.force_scale.minCoeff();
    s /= static_cast<double>(std::max<std::size_t>(1, robot.cases.size()));
  }
  if (!std::isfinite(s) || !(s > 0.0)) throw Error("--force-scale: the contact forces' scale must be a finite number > 0 (N)");
  MovingContactOptions o;
  o.challenger_force_sigma = 0.3 * s;
  o.initial_force_variance = s * s;
  return o;
}

struct MovingReplay::Impl {
  Impl(const GeneratedRobot& g, const std::vector<DynamicContactCase>& cases, const MovingContactOptions& options,
       ImuFilterOptions filter)
      : estimator(cases, options), front(g.plates, g.rates, filter) {}
  DynamicMovingContactEstimator<2> estimator;
  ImuLogFrontEnd front;
  std::vector<std::string> names;
  Eigen::MatrixXd basis;              ///< [U_1,0 .. U_1,N-1]
  std::vector<Eigen::Index> offset;   ///< case i's first column in basis
  Eigen::VectorXd xi;                 ///< one case's share (case_shape())
  ReplayStep last;
};

namespace {

std::vector<DynamicContactCase> moving_cases(const GeneratedRobot& robot, const ReplayNoiseOptions& noise) {
  if (robot.cases.size() < 2)
    throw Error("--moving: robot `" + robot.robot.name + "` has one contact case; the moving contact is between two or more "
                "(replay it with --case)");
  for (const GeneratedCase& c : robot.cases)
    if (c.model.pressure_inputs > 0)
      throw Error("--moving: robot `" + robot.robot.name + "` has pressure chambers, which the moving-contact estimator does not "
                  "take (their response would have to be carried across a move, include/proprio/moving_contact.hpp); replay one "
                  "case with --case NAME");
  refuse_placed_imus(robot);
  std::vector<DynamicContactCase> cases;
  for (std::size_t i = 0; i < robot.cases.size(); ++i)
    cases.push_back({runtime_model(robot, i), runtime_sensors(robot, i), replay_noise(robot, i, noise), robot.cases[i].force_basis});
  return cases;
}

}  // namespace

MovingReplay::MovingReplay(const GeneratedRobot& robot, const MovingContactOptions& options, ImuFilterOptions filter,
                           ReplayNoiseOptions noise) {
  impl_ = std::make_unique<Impl>(robot, moving_cases(robot, noise), options, with_up(robot, filter));
  const Status st = impl_->estimator.status();
  if (st != Status::ok)
    throw Error(std::string("replay: the moving-contact estimator refuses the generated cases or its options (") + to_string(st) + ")");
  Eigen::Index columns = 0;
  for (const GeneratedCase& c : robot.cases) {
    impl_->names.push_back(c.model.name);
    impl_->offset.push_back(columns);
    columns += c.model.U1.cols();
  }
  impl_->basis.resize(robot.cases.front().model.U1.rows(), columns);
  for (std::size_t i = 0; i < robot.cases.size(); ++i)
    impl_->basis.middleCols(impl_->offset[i], robot.cases[i].model.U1.cols()) = robot.cases[i].model.U1;
}

MovingReplay::~MovingReplay() = default;

const ReplayStep& MovingReplay::step(double t, const Eigen::Ref<const Eigen::VectorXd>& accel,
                                     const Eigen::Ref<const Eigen::VectorXd>& gyro, const Eigen::Ref<const Eigen::VectorXd>& applied) {
  Impl& s = *impl_;
  if (applied.size() != 0) throw Error("replay: a sample has " + std::to_string(applied.size()) + " pressures, the robot none");
  const Eigen::VectorXd& y = s.front.measure(t, accel, gyro);
  s.last.t = t;
  s.last.status = s.estimator.step(y, s.front.mask());
  s.last.contact_case = s.estimator.active_case();
  s.last.nis = s.estimator.last_nis();
  s.last.force = s.estimator.force();
  return s.last;
}

void MovingReplay::set_rest(const SensorLog& rest, const std::string& source) { impl_->front.set_rest(rest, source); }
const std::string& MovingReplay::case_name() const { return impl_->names[impl_->estimator.active_case()]; }
std::uint64_t MovingReplay::switches() const { return impl_->estimator.switches(); }
const Eigen::MatrixXd& MovingReplay::shape_basis() const { return impl_->basis; }
const std::vector<std::string>& MovingReplay::case_names() const { return impl_->names; }

Eigen::VectorXd MovingReplay::shape_coordinates() const {
  Eigen::VectorXd out(impl_->basis.cols());
  for (std::size_t i = 0; i < impl_->names.size(); ++i) {
    impl_->estimator.case_shape(i, impl_->xi);
    out.segment(impl_->offset[i], impl_->xi.size()) = impl_->xi;
  }
  return out;
}

// ---- rows and requests -------------------------------------------------------------------------

std::string replay_case(const RobotSpec& robot, const ReplayRequest& request) {
  if (request.markers.empty() != request.marker_sites.empty())
    throw Error(request.markers.empty() ? "--marker-sites needs --markers FILE" : "--markers needs --marker-sites FILE");
  if (request.moving) {
    if (!request.contact_case.empty()) throw Error("--moving runs every contact case; it takes no --case");
    if (request.strategy != ReplayStrategy::automatic)
      throw Error("--moving runs the moving-contact estimator; it takes no --strategy");
    if (robot.contacts.size() < 2)
      throw Error("--moving: robot `" + robot.name + "` has one contact case; the moving contact is between two or more "
                  "(replay it with --case)");
    return "moving";
  }
  if (!request.contact_case.empty()) return robot.contacts[index_of_case(robot, request.contact_case)].name;
  if (robot.contacts.size() == 1) return robot.contacts.front().name;
  std::string names;
  for (const ContactSpec& c : robot.contacts) names += (names.empty() ? "" : ", ") + c.name;
  throw Error("robot `" + robot.name + "` has " + std::to_string(robot.contacts.size()) +
              " contact cases: choose one with --case NAME, or --moving (" + names + ")");
}

std::string estimates_header(const CaseReplay& replay) {
  std::string s = "t,case,fx,fy,fz";
  for (int i = 0; i < replay.r(); ++i) s += ",xi" + std::to_string(i);
  return s + ",nis,status";
}

std::string estimates_row(const CaseReplay& replay, const ReplayStep& step) {
  std::string s;
  detail::append_number(s, step.t);
  s += "," + replay.case_name();
  for (int c = 0; c < 3; ++c) s += ",", detail::append_number(s, step.force(c));
  const Eigen::VectorXd xi = replay.xi();
  for (Eigen::Index i = 0; i < xi.size(); ++i) s += ",", detail::append_number(s, xi(i));
  s += ",";
  detail::append_number(s, step.nis);
  return s + "," + to_string(step.status);
}

std::string estimates_header(const MovingReplay&) { return "t,case,fx,fy,fz,nis,status"; }

std::string estimates_row(const MovingReplay& replay, const ReplayStep& step) {
  std::string s;
  detail::append_number(s, step.t);
  s += "," + replay.case_names()[step.contact_case];
  for (int c = 0; c < 3; ++c) s += ",", detail::append_number(s, step.force(c));
  s += ",";
  detail::append_number(s, step.nis);
  return s + "," + to_string(step.status);
}

namespace {

using Clock = std::chrono::steady_clock;

std::string strategy_name(ReplayStrategy s) {
  return s == ReplayStrategy::AugmentedKalman ? "AugmentedKalman" : "StaticLeastSquares";
}
std::string strategy_name(const CaseReplay& r) { return strategy_name(r.strategy()); }
std::string strategy_name(const MovingReplay&) { return "MovingContactEstimator"; }
void add_switches(const CaseReplay&, ReplaySummary&) {}
void add_switches(const MovingReplay& r, ReplaySummary& out) { out.switches = r.switches(); }

// The running sums behind report.json's realtime factor and NIS mean.
struct StepStats {
  std::size_t samples = 0, updates = 0;
  double first_t = 0.0, last_t = 0.0, nis_sum = 0.0, step_s = 0.0;
  void add(const ReplayStep& s, double seconds) {
    if (samples++ == 0) first_t = s.t;
    last_t = s.t;
    step_s += seconds;
    if (s.status == Status::ok) ++updates, nis_sum += s.nis;
  }
  void into(ReplaySummary& out) const {
    out.samples = samples;
    out.updates = updates;
    out.duration_s = last_t - first_t;
    out.step_time_s = step_s;
    out.realtime_factor = step_s > 0.0 ? out.duration_s / step_s : 0.0;
    out.nis_mean = updates ? nis_sum / static_cast<double>(updates) : std::numeric_limits<double>::quiet_NaN();
  }
};

template <class Replay>
const ReplayStep& timed_step(Replay& replay, StepStats& stats, double t, const Eigen::Ref<const Eigen::VectorXd>& accel,
                             const Eigen::Ref<const Eigen::VectorXd>& gyro, const Eigen::Ref<const Eigen::VectorXd>& pressure) {
  const Clock::time_point t0 = Clock::now();
  const ReplayStep& s = replay.step(t, accel, gyro, pressure);
  stats.add(s, std::chrono::duration<double>(Clock::now() - t0).count());
  return s;
}

// The log sample at time `t`: the nearest, if within half the log's median sample period.
std::optional<std::size_t> sample_at(const std::vector<double>& times, double half_period, double t) {
  if (times.empty()) return std::nullopt;
  const auto it = std::lower_bound(times.begin(), times.end(), t);
  std::size_t k = static_cast<std::size_t>(it - times.begin());
  if (k == times.size() || (k > 0 && t - times[k - 1] < times[k] - t)) --k;
  if (std::abs(times[k] - t) > half_period) return std::nullopt;
  return k;
}

double half_median_period(const std::vector<double>& t) {
  if (t.size() < 2) return 0.0;
  std::vector<double> d(t.size() - 1);
  for (std::size_t k = 1; k < t.size(); ++k) d[k - 1] = t[k] - t[k - 1];
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return 0.5 * d[d.size() / 2];
}

ImuFilterOptions filter_options(const ReplayRequest& request) {
  ImuFilterOptions o;
  o.tilt_gain = request.tilt_gain;
  return o;
}

// DIR/replay.png: the estimated contact force per component against the force sensor's, and the
// markers' error per frame, the panels of what was given.
std::filesystem::path replay_plot(const std::filesystem::path& dir, const std::string& contact_case, const std::vector<double>& t,
                                  const Eigen::Matrix3Xd& force, const ForceLog* sensor, const Curve& marker_error) {
  std::vector<Panel> panels;
  for (int c = 0; c < 3; ++c) {
    Panel p{std::string("f") + "xyz"[c] + " (N)", {}};
    if (sensor) {
      Curve measured{"force sensor", {}, {}, "lines lw 2"};
      for (std::size_t j = 0; j < sensor->samples(); ++j)
        if (std::isfinite(sensor->force(c, static_cast<Eigen::Index>(j))))
          measured.x.push_back(sensor->t[j]), measured.y.push_back(sensor->force(c, static_cast<Eigen::Index>(j)));
      p.curves.push_back(std::move(measured));
    }
    Curve estimated{"estimated", t, std::vector<double>(t.size()), "lines"};
    for (std::size_t k = 0; k < t.size(); ++k) estimated.y[k] = force(c, static_cast<Eigen::Index>(k));
    p.curves.push_back(std::move(estimated));
    panels.push_back(std::move(p));
  }
  if (!marker_error.x.empty()) panels.push_back({"marker error (mm)", {marker_error}});
  const std::string what = contact_case == "moving" ? "the moving contact" : "contact case " + contact_case;
  return plot(dir, "replay", "proprio estimate: " + what, "t (s)", panels);
}

}  // namespace

namespace {

// What replay_to_directory() read and checked before any work.
struct ReplayInputs {
  SensorLog log;
  Eigen::MatrixXd applied;  ///< applied_pressures(log)
  std::optional<MarkerRecord> markers;
  std::optional<Registration> registration;
  SparseMatrix Tm;
  std::vector<MarkerSite> record_sites;  ///< the sites in the record's marker order
  std::optional<ForceLog> force_log;
};

template <class Replay>
ReplaySummary run_to_directory(Replay& replay, const std::string& name, const FemModel& model, const ReplayRequest& request,
                               const ReplayInputs& in, const std::filesystem::path& dir) {
  const SensorLog& log = in.log;
  const std::optional<MarkerRecord>& markers = in.markers;
  const std::optional<ForceLog>& force_log = in.force_log;
  const Eigen::MatrixXd& basis = replay.shape_basis();
  if (basis.rows() != model.n())
    throw Error("replay: the generated cases have " + std::to_string(basis.rows()) + " dofs, the model " + std::to_string(model.n()));

  std::filesystem::create_directories(dir);
  ReplaySummary out;
  out.contact_case = name;
  out.strategy = strategy_name(replay);
  const Eigen::Index n = static_cast<Eigen::Index>(log.samples());
  Eigen::MatrixXd coordinates(basis.cols(), n);
  Eigen::Matrix3Xd force(3, n);
  std::vector<std::size_t> active(static_cast<std::size_t>(n));
  StepStats stats;
  std::string csv = estimates_header(replay) + "\n";
  for (Eigen::Index k = 0; k < n; ++k) {
    const ReplayStep& s = timed_step(replay, stats, log.t[static_cast<std::size_t>(k)], log.accel.col(k), log.gyro.col(k),
                                     in.applied.col(k));
    coordinates.col(k) = replay.shape_coordinates();
    force.col(k) = s.force;
    active[static_cast<std::size_t>(k)] = s.contact_case;
    csv += estimates_row(replay, s) + "\n";
  }
  stats.into(out);
  add_switches(replay, out);
  recordings::write_text(dir / "estimates.csv", csv);
  out.files.push_back(dir / "estimates.csv");

  const double half = half_median_period(log.t);
  Curve marker_error{"estimated against measured", {}, {}, "points pt 7 ps 0.3"};  // per marker frame, RMS over its markers (mm)
  if (markers) {
    out.registration_rms_m = in.registration->rms;
    MarkerRecord estimated;
    estimated.markers = markers->markers;
    std::vector<Eigen::VectorXd> columns;
    double sum2 = 0.0;
    std::size_t count = 0;
    for (std::size_t f = 0; f < markers->frames(); ++f) {
      const std::optional<std::size_t> k = sample_at(log.t, half, markers->t[f]);
      if (!k) continue;
      const Eigen::VectorXd u = in.Tm * (basis * coordinates.col(static_cast<Eigen::Index>(*k)));
      Eigen::VectorXd p(u.size());
      double frame_sum2 = 0.0;
      std::size_t frame_count = 0;
      for (std::size_t j = 0; j < in.record_sites.size(); ++j) {
        const auto J = static_cast<Eigen::Index>(3 * j);
        p.segment<3>(J) = in.record_sites[j].at + u.segment<3>(J);
        const Eigen::Vector3d seen = markers->positions.col(static_cast<Eigen::Index>(f)).segment<3>(J);
        if (!in.registration->inlier[j] || !seen.allFinite()) continue;
        frame_sum2 += (in.registration->camera_to_model.apply(seen) - p.segment<3>(J)).squaredNorm();
        ++frame_count;
      }
      if (frame_count > 0) {
        marker_error.x.push_back(markers->t[f]);
        marker_error.y.push_back(1e3 * std::sqrt(frame_sum2 / static_cast<double>(frame_count)));
      }
      sum2 += frame_sum2;
      count += frame_count;
      estimated.t.push_back(markers->t[f]);
      columns.push_back(p);
    }
    if (count == 0)
      throw RecordingError(request.markers.string() + ": no frame with a marker seen falls on a sample of " + request.log.string());
    out.marker_rms_m = std::sqrt(sum2 / static_cast<double>(count));
    estimated.positions.resize(static_cast<Eigen::Index>(3 * estimated.markers.size()), static_cast<Eigen::Index>(columns.size()));
    for (std::size_t f = 0; f < columns.size(); ++f) estimated.positions.col(static_cast<Eigen::Index>(f)) = columns[f];
    const std::filesystem::path file = dir / (request.markers.extension() == ".trc" ? "markers_estimated.trc" : "markers_estimated.csv");
    write_markers(file, estimated);
    out.files.push_back(file);
  }
  if (force_log) {
    Eigen::Vector3d err2 = Eigen::Vector3d::Zero(), true2 = Eigen::Vector3d::Zero();
    std::size_t count = 0, named = 0, right = 0;
    for (std::size_t j = 0; j < force_log->samples(); ++j) {
      const Eigen::Vector3d f = force_log->force.col(static_cast<Eigen::Index>(j));
      const std::optional<std::size_t> k = sample_at(log.t, half, force_log->t[j]);
      if (!k) continue;
      if (request.moving && !force_log->contact_case.empty() && force_log->contact_case[j] >= 0) {
        ++named;
        if (static_cast<std::size_t>(force_log->contact_case[j]) == active[*k]) ++right;
      }
      if (!f.allFinite()) continue;
      err2 += (f - force.col(static_cast<Eigen::Index>(*k))).cwiseAbs2();
      true2 += f.cwiseAbs2();
      ++count;
    }
    if (count == 0)
      throw RecordingError(request.force_log.string() + ": no force sample falls on a sample of " + request.log.string());
    const double c = static_cast<double>(count);
    out.force_rms_error_n = std::sqrt(err2.sum() / c);
    out.force_rel_rms_error = true2.sum() > 0.0 ? *out.force_rms_error_n / std::sqrt(true2.sum() / c)
                                                : std::numeric_limits<double>::quiet_NaN();
    out.force_axis_rms_error_n = (err2 / c).cwiseSqrt();
    out.force_axis_rms_n = (true2 / c).cwiseSqrt();
    if (named > 0) {
      out.case_accuracy = static_cast<double>(right) / static_cast<double>(named);
      out.case_samples = named;
    }
  }
  try {
    out.files.push_back(replay_plot(dir, name, log.t, force, force_log ? &*force_log : nullptr, marker_error));
  } catch (const Error& e) {
    out.warnings.push_back(std::string("no plot: ") + e.what());  // the numbers stand
  }
  if (request.vtu_frames > 0) {
    const std::filesystem::path shapes = dir / "shapes";
    std::filesystem::create_directories(shapes);
    const Eigen::Index every = std::max<Eigen::Index>(1, n / request.vtu_frames);
    std::vector<PvdEntry> entries;
    for (Eigen::Index k = 0; k < n; k += every) {
      char file[32];
      std::snprintf(file, sizeof file, "step_%06ld.vtu", static_cast<long>(k));
      write_vtu_displacement(shapes / file, model, basis * coordinates.col(k));
      entries.push_back({log.t[static_cast<std::size_t>(k)], std::filesystem::path("shapes") / file});
    }
    write_pvd(dir / "shapes.pvd", entries);
    out.files.push_back(dir / "shapes.pvd");
  }
  out.files.push_back(dir / "report.json");
  recordings::write_text(dir / "report.json", replay_report_json(out) + "\n");
  return out;
}

template <class Replay>
ReplaySummary run_stream(Replay& replay, const std::string& name, const GeneratedRobot& robot, std::istream& in,
                         const std::string& source, std::ostream& out) {
  SensorLogReader reader(in, source, robot.robot);
  out << estimates_header(replay) << std::endl;  // std::endl: a robot's pipe reads each line as it comes
  StepStats stats;
  SensorSample sample;
  // The pressures applied before each sample are the previous row's (applied_pressures()); the
  // next row is not read yet, so a missing one holds the last applied (CaseReplay::step()).
  Eigen::VectorXd applied = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(reader.chambers().size()));
  while (reader.next(sample)) {
    const ReplayStep& s = timed_step(replay, stats, sample.t, sample.accel, sample.gyro, applied);
    applied = sample.pressure;
    out << estimates_row(replay, s) << std::endl;
  }
  ReplaySummary summary;
  summary.contact_case = name;
  summary.strategy = strategy_name(replay);
  stats.into(summary);
  add_switches(replay, summary);
  return summary;
}

}  // namespace

ReplaySummary replay_to_directory(const GeneratedRobot& robot, const FemModel& model, const ReplayRequest& request,
                                  const std::filesystem::path& dir) {
  // every input is read, and refused, before any work or output
  const std::string name = replay_case(robot.robot, request);
  ReplayInputs in;
  in.log = read_sensor_log(request.log, robot.robot);
  if (in.log.samples() == 0) throw RecordingError(request.log.string() + ": no samples");
  try {
    in.applied = applied_pressures(in.log);
  } catch (const RecordingError& e) {
    throw RecordingError(request.log.string() + ": " + e.what());
  }
  std::vector<MarkerSite> sites;
  if (!request.markers.empty()) {
    in.markers = read_markers(request.markers);
    sites = read_marker_sites(request.marker_sites);
  }
  if (!request.force_log.empty()) {
    in.force_log = read_force_log(request.force_log);
    for (std::size_t j = 0; j < in.force_log->contact_case.size(); ++j)
      if (in.force_log->contact_case[j] >= static_cast<int>(robot.robot.contacts.size()))
        throw RecordingError(request.force_log.string() + ": sample " + std::to_string(j + 1) + " names contact case " +
                             std::to_string(in.force_log->contact_case[j]) + "; robot `" + robot.robot.name + "` has " +
                             std::to_string(robot.robot.contacts.size()) + " (0 to " +
                             std::to_string(robot.robot.contacts.size() - 1) + ")");
  }
  std::optional<CaseReplay> one;
  std::optional<MovingReplay> moving;
  if (request.moving) moving.emplace(robot, replay_moving_options(robot, request.force_scale_n), filter_options(request), request.noise);
  else one.emplace(robot, name, request.strategy, filter_options(request), request.noise);
  if (!request.rest.empty()) {
    const SensorLog rest = read_sensor_log(request.rest, robot.robot);
    if (moving) moving->set_rest(rest, request.rest.string());
    else one->set_rest(rest, request.rest.string());
  }
  if (in.markers) {
    in.registration = register_markers(*in.markers, sites);
    for (const std::string& m : in.markers->markers)
      in.record_sites.push_back(*std::find_if(sites.begin(), sites.end(), [&](const MarkerSite& s) { return s.name == m; }));
    in.Tm = marker_operator(model, in.record_sites, RegistrationOptions{}.outlier_distance);
  }
  return moving ? run_to_directory(*moving, name, model, request, in, dir) : run_to_directory(*one, name, model, request, in, dir);
}

ReplaySummary replay_stream(const GeneratedRobot& robot, const ReplayRequest& request, std::istream& in,
                            const std::string& source, std::ostream& out) {
  const std::string name = replay_case(robot.robot, request);
  std::optional<SensorLog> rest;
  if (!request.rest.empty()) rest = read_sensor_log(request.rest, robot.robot);
  if (request.moving) {
    MovingReplay replay(robot, replay_moving_options(robot, request.force_scale_n), filter_options(request), request.noise);
    if (rest) replay.set_rest(*rest, request.rest.string());
    return run_stream(replay, name, robot, in, source, out);
  }
  CaseReplay replay(robot, name, request.strategy, filter_options(request), request.noise);
  if (rest) replay.set_rest(*rest, request.rest.string());
  return run_stream(replay, name, robot, in, source, out);
}

std::string replay_report_json(const ReplaySummary& s, int indent) {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json j = {{"case", s.contact_case},
                      {"strategy", s.strategy},
                      {"samples", s.samples},
                      {"updates", s.updates},
                      {"duration_s", s.duration_s},
                      {"step_time_s", s.step_time_s},
                      {"realtime_factor", number(s.realtime_factor)},
                      {"nis_mean", number(s.nis_mean)}};
  if (s.registration_rms_m) j["registration_rms_m"] = number(*s.registration_rms_m);
  if (s.marker_rms_m) j["marker_rms_m"] = number(*s.marker_rms_m);
  if (s.force_rms_error_n) j["force_rms_error_n"] = number(*s.force_rms_error_n);
  if (s.force_rel_rms_error) j["force_rel_rms_error"] = number(*s.force_rel_rms_error);
  auto xyz = [&](const Eigen::Vector3d& v) { return nlohmann::json{{"x", number(v.x())}, {"y", number(v.y())}, {"z", number(v.z())}}; };
  if (s.force_axis_rms_error_n) j["force_axis_rms_error_n"] = xyz(*s.force_axis_rms_error_n);
  if (s.force_axis_rms_n) j["force_axis_rms_n"] = xyz(*s.force_axis_rms_n);
  if (s.switches) j["switches"] = *s.switches;
  if (s.case_accuracy) j["case_accuracy"] = number(*s.case_accuracy), j["case_samples"] = s.case_samples;
  return j.dump(indent);
}

}  // namespace proprio::codegen
