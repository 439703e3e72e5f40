// Replay of a sensor log through the online estimator of one contact case (replay.hpp,
// docs/replay.md). The offline library's one translation unit instantiating the run-time-sized
// estimators (AugmentedKalman, StaticLeastSquares).
#include "proprio/codegen/replay.hpp"

#include <algorithm>
#include <cmath>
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

struct CaseReplay::Impl {
  using Kalman = DynamicEstimator<strategies::AugmentedKalman>;
  using LeastSquares = DynamicEstimator<strategies::StaticLeastSquares>;
  Impl(const GeneratedRobot& g, std::size_t index, ReplayStrategy strategy, ImuFilterOptions filter)
      : front(g.plates, g.rates, filter),
        force_basis(g.cases[index].force_basis),
        U1(g.cases[index].model.U1),
        pressure(Eigen::VectorXd::Zero(g.cases[index].model.pressure_inputs)) {
    if (strategy == ReplayStrategy::StaticLeastSquares) {
      StaticLeastSquaresOptions o;
      o.lambda = g.cases[index].lambda;  // the generated static gain's (docs/codegen.md)
      o.compute_likelihood = true;       // the quasi-static residual, reported as the NIS
      least_squares = std::make_unique<LeastSquares>(runtime_model(g, index), runtime_sensors(g, index),
                                                     runtime_default_noise(g, index), o);
    } else {
      kalman = std::make_unique<Kalman>(runtime_model(g, index), runtime_sensors(g, index), runtime_default_noise(g, index));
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
  Eigen::VectorXd pressure;  ///< held over a missing sample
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
                       ImuFilterOptions filter)
    : name_(contact_case), index_(index_of_case(robot.robot, contact_case)) {
  if (index_ >= robot.cases.size() || robot.cases[index_].model.name != contact_case)
    throw Error("internal: the generated cases of robot `" + robot.robot.name + "` are not the robot file's");
  if (robot.robot.sensors.imus.size() != robot.plates.size())
    throw Error("replay: robot `" + robot.robot.name + "` places its IMUs (sensors.place); the sensor log names them, so "
                "give their sites in sensors.imus (docs/robot-file.md)");
  const bool chambers = robot.cases[index_].model.pressure_inputs > 0;
  if (strategy == ReplayStrategy::automatic) strategy = chambers ? ReplayStrategy::AugmentedKalman : ReplayStrategy::StaticLeastSquares;
  if (strategy == ReplayStrategy::StaticLeastSquares && chambers)
    throw Error("--strategy StaticLeastSquares: case `" + contact_case + "` has pressure chambers, which it cannot take (MATH.md §5); "
                "use AugmentedKalman");
  // World up is the opposite of the robot file's gravity (docs/robot-file.md, "gravity").
  if (robot.robot.gravity) filter.up = -robot.robot.gravity->normalized();
  impl_ = std::make_unique<Impl>(robot, index_, strategy, filter);
  const Status st = impl_->visit([](auto& e) { return e.status(); });
  if (st != Status::ok)
    throw Error("replay: the estimator of case `" + contact_case + "` refuses the generated model (" + to_string(st) + ")");
}

ReplayStrategy CaseReplay::strategy() const {
  return impl_->kalman ? ReplayStrategy::AugmentedKalman : ReplayStrategy::StaticLeastSquares;
}

CaseReplay::~CaseReplay() = default;

const ReplayStep& CaseReplay::step(double t, const Eigen::Ref<const Eigen::VectorXd>& accel,
                                   const Eigen::Ref<const Eigen::VectorXd>& gyro, const Eigen::Ref<const Eigen::VectorXd>& pressure) {
  Impl& s = *impl_;
  if (pressure.size() != s.pressure.size())
    throw Error("replay: a sample has " + std::to_string(pressure.size()) + " pressures, the case " + std::to_string(s.pressure.size()));
  for (Eigen::Index c = 0; c < pressure.size(); ++c)
    if (std::isfinite(pressure(c))) s.pressure(c) = pressure(c);
  const Eigen::VectorXd& y = s.front.measure(t, accel, gyro);
  s.last.t = t;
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

// ---- rows and requests -------------------------------------------------------------------------

std::string replay_case(const RobotSpec& robot, const ReplayRequest& request) {
  if (request.markers.empty() != request.marker_sites.empty())
    throw Error(request.markers.empty() ? "--marker-sites needs --markers FILE" : "--markers needs --marker-sites FILE");
  if (request.moving)
    throw Error("--moving: the moving-contact estimator (include/proprio/moving_contact.hpp) has compile-time sizes only; "
                "replay one contact case with --case NAME, or run MovingContactEstimator<cases> on the generated types "
                "(docs/replay.md)");
  if (!request.contact_case.empty()) return robot.contacts[index_of_case(robot, request.contact_case)].name;
  if (robot.contacts.size() == 1) return robot.contacts.front().name;
  std::string names;
  for (const ContactSpec& c : robot.contacts) names += (names.empty() ? "" : ", ") + c.name;
  throw Error("robot `" + robot.name + "` has " + std::to_string(robot.contacts.size()) +
              " contact cases: choose one with --case NAME (" + names + ")");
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

namespace {

using Clock = std::chrono::steady_clock;

std::string strategy_name(ReplayStrategy s) {
  return s == ReplayStrategy::AugmentedKalman ? "AugmentedKalman" : "StaticLeastSquares";
}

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

const ReplayStep& timed_step(CaseReplay& replay, StepStats& stats, double t, const Eigen::Ref<const Eigen::VectorXd>& accel,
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
  return plot(dir, "replay", "proprio estimate: contact case " + contact_case, "t (s)", panels);
}

}  // namespace

ReplaySummary replay_to_directory(const GeneratedRobot& robot, const FemModel& model, const ReplayRequest& request,
                                  const std::filesystem::path& dir) {
  // every input is read, and refused, before any work or output
  const std::string name = replay_case(robot.robot, request);
  const SensorLog log = read_sensor_log(request.log, robot.robot);
  if (log.samples() == 0) throw RecordingError(request.log.string() + ": no samples");
  std::optional<MarkerRecord> markers;
  std::vector<MarkerSite> sites;
  if (!request.markers.empty()) {
    markers = read_markers(request.markers);
    sites = read_marker_sites(request.marker_sites);
  }
  std::optional<ForceLog> force_log;
  if (!request.force_log.empty()) force_log = read_force_log(request.force_log);
  CaseReplay replay(robot, name, request.strategy, filter_options(request));
  if (!request.rest.empty()) replay.set_rest(read_sensor_log(request.rest, robot.robot), request.rest.string());
  std::optional<Registration> registration;
  SparseMatrix Tm;
  std::vector<MarkerSite> record_sites;  // the sites in the record's marker order
  if (markers) {
    registration = register_markers(*markers, sites);
    for (const std::string& m : markers->markers)
      record_sites.push_back(*std::find_if(sites.begin(), sites.end(), [&](const MarkerSite& s) { return s.name == m; }));
    Tm = marker_operator(model, record_sites, RegistrationOptions{}.outlier_distance);
  }
  if (replay.U1().rows() != model.n())
    throw Error("replay: the generated case has " + std::to_string(replay.U1().rows()) + " dofs, the model " + std::to_string(model.n()));

  std::filesystem::create_directories(dir);
  ReplaySummary out;
  out.contact_case = name;
  out.strategy = strategy_name(replay.strategy());
  const Eigen::Index n = static_cast<Eigen::Index>(log.samples());
  Eigen::MatrixXd xi(replay.r(), n);
  Eigen::Matrix3Xd force(3, n);
  StepStats stats;
  std::string csv = estimates_header(replay) + "\n";
  for (Eigen::Index k = 0; k < n; ++k) {
    const ReplayStep& s = timed_step(replay, stats, log.t[static_cast<std::size_t>(k)], log.accel.col(k), log.gyro.col(k),
                                     log.pressure.col(k));
    xi.col(k) = replay.xi();
    force.col(k) = s.force;
    csv += estimates_row(replay, s) + "\n";
  }
  stats.into(out);
  recordings::write_text(dir / "estimates.csv", csv);
  out.files.push_back(dir / "estimates.csv");

  const double half = half_median_period(log.t);
  Curve marker_error{"estimated against measured", {}, {}, "points pt 7 ps 0.3"};  // per marker frame, RMS over its markers (mm)
  if (markers) {
    out.registration_rms_m = registration->rms;
    MarkerRecord estimated;
    estimated.markers = markers->markers;
    std::vector<Eigen::VectorXd> columns;
    double sum2 = 0.0;
    std::size_t count = 0;
    for (std::size_t f = 0; f < markers->frames(); ++f) {
      const std::optional<std::size_t> k = sample_at(log.t, half, markers->t[f]);
      if (!k) continue;
      const Eigen::VectorXd u = Tm * (replay.U1() * xi.col(static_cast<Eigen::Index>(*k)));
      Eigen::VectorXd p(u.size());
      double frame_sum2 = 0.0;
      std::size_t frame_count = 0;
      for (std::size_t j = 0; j < record_sites.size(); ++j) {
        const auto J = static_cast<Eigen::Index>(3 * j);
        p.segment<3>(J) = record_sites[j].at + u.segment<3>(J);
        const Eigen::Vector3d seen = markers->positions.col(static_cast<Eigen::Index>(f)).segment<3>(J);
        if (!registration->inlier[j] || !seen.allFinite()) continue;
        frame_sum2 += (registration->camera_to_model.apply(seen) - p.segment<3>(J)).squaredNorm();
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
    std::size_t count = 0;
    for (std::size_t j = 0; j < force_log->samples(); ++j) {
      const Eigen::Vector3d f = force_log->force.col(static_cast<Eigen::Index>(j));
      const std::optional<std::size_t> k = sample_at(log.t, half, force_log->t[j]);
      if (!k || !f.allFinite()) continue;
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
      write_vtu_displacement(shapes / file, model, replay.U1() * xi.col(k));
      entries.push_back({log.t[static_cast<std::size_t>(k)], std::filesystem::path("shapes") / file});
    }
    write_pvd(dir / "shapes.pvd", entries);
    out.files.push_back(dir / "shapes.pvd");
  }
  out.files.push_back(dir / "report.json");
  recordings::write_text(dir / "report.json", replay_report_json(out) + "\n");
  return out;
}

ReplaySummary replay_stream(const GeneratedRobot& robot, const ReplayRequest& request, std::istream& in,
                            const std::string& source, std::ostream& out) {
  const std::string contact_case = replay_case(robot.robot, request);
  CaseReplay replay(robot, contact_case, request.strategy, filter_options(request));
  if (!request.rest.empty()) replay.set_rest(read_sensor_log(request.rest, robot.robot), request.rest.string());
  SensorLogReader reader(in, source, robot.robot);
  out << estimates_header(replay) << std::endl;  // std::endl: a robot's pipe reads each line as it comes
  StepStats stats;
  SensorSample sample;
  while (reader.next(sample)) {
    const ReplayStep& s = timed_step(replay, stats, sample.t, sample.accel, sample.gyro, sample.pressure);
    out << estimates_row(replay, s) << std::endl;
  }
  ReplaySummary summary;
  summary.contact_case = contact_case;
  summary.strategy = strategy_name(replay.strategy());
  stats.into(summary);
  return summary;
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
  return j.dump(indent);
}

}  // namespace proprio::codegen
