// Running a scenario on the full-order PMI scheme and writing the ground truth of `proprio
// simulate` (file formats: docs/simulate-output.md).
#include <Eigen/Geometry>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "io/number_text.hpp"
#include "io/output_folder.hpp"
#include "linalg/normal_draws.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/recordings.hpp"
#include "proprio/codegen/registration.hpp"
#include "proprio/codegen/sensors.hpp"
#include "proprio/codegen/simulate.hpp"
#include "proprio/codegen/vtu.hpp"

namespace proprio::codegen {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// RFC 4180 quoting for a CSV field that holds a name.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string zero_padded(long k, int width) {
  std::string digits = std::to_string(k);
  if (static_cast<int>(digits.size()) < width)
    digits.insert(0, static_cast<std::size_t>(width) - digits.size(), '0');
  return digits;
}

void check_inputs(const FemModel& model, const InputSeries& inputs) {
  const Eigen::Index samples = inputs.force.cols();
  if (samples < 1) throw Error("simulate: the input series is empty");
  if (!(inputs.dt > 0.0)) throw Error("simulate: the input series has no positive time step");
  if (inputs.pressure.cols() != samples || inputs.pressure.rows() != model.p())
    throw Error("simulate: the input series has " + std::to_string(inputs.pressure.rows()) +
                " x " + std::to_string(inputs.pressure.cols()) + " pressures, expected " +
                std::to_string(model.p()) + " chambers x " + std::to_string(samples) +
                " samples");
  if (static_cast<Eigen::Index>(inputs.contact.size()) != samples)
    throw Error("simulate: the input series has " + std::to_string(inputs.contact.size()) +
                " contact entries for " + std::to_string(samples) + " samples");
  const int cases = static_cast<int>(model.contacts.size());
  for (int c : inputs.contact)
    if (c < -1 || c >= cases)
      throw ModelError("simulate: the input series uses contact case " + std::to_string(c) +
                       ", the model has " + std::to_string(cases) + " (-1 = none)");
}

std::string contact_label(const SimulationRecord& r, int c) {
  return c < 0 ? std::string("none") : r.contact_names[static_cast<std::size_t>(c)];
}

void write_file(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  if (!out) throw Error("simulate: cannot open " + file.string() + " for writing");
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out) throw Error("simulate: writing " + file.string() + " failed");
}

nlohmann::json options_json(const RandomInputOptions& o, const SimulationRecord& r) {
  nlohmann::json schedule = nlohmann::json::array();
  for (int c : o.contact_schedule) schedule.push_back(contact_label(r, c));
  return {{"algorithm",
           "white Gaussian noise (Box-Muller on std::mt19937_64(seed)) through Butterworth "
           "low-pass filters, see docs/simulate-output.md"},
          {"seed", o.seed},
          {"duration_s", o.duration},
          {"dt_s", o.dt},
          {"force_rms_N", o.force_rms},
          {"force_peak_N", o.force_peak},
          {"force_cutoff_hz", o.force_cutoff_hz},
          {"force_filter_order", o.force_filter_order},
          {"force_highpass_hz", o.force_highpass_hz},
          {"force_mean_N", {o.force_mean.x(), o.force_mean.y(), o.force_mean.z()}},
          {"warmup_s", o.warmup},
          {"pressure_max_Pa", o.pressure_max},
          {"pressure_cutoff_hz", o.pressure_cutoff_hz},
          {"pressure_ramp_s", o.pressure_ramp},
          {"ramp_s", o.ramp},
          {"contact_schedule", schedule},
          {"switch_period_s", o.switch_period},
          {"switch_taper_s", o.switch_taper}};
}

// x = K^-1 (A_e f + B_p p + M g): the static equilibrium under these inputs and the body load.
Eigen::VectorXd static_equilibrium(const FemModel& model, int contact_case, const Eigen::Vector3d& force,
                                   const Eigen::VectorXd& pressure) {
  Eigen::VectorXd u = Eigen::VectorXd::Zero(model.n());
  if (contact_case >= 0) u += model.contacts[static_cast<std::size_t>(contact_case)].A_e * force;
  if (model.p() > 0) u += model.B_p * pressure;
  if (model.body_load.size() > 0) u += model.body_load;
  if (u.squaredNorm() == 0.0) return u;
  const Eigen::VectorXd x = model.K_factor()->solve(u);
  if (!x.allFinite()) throw Error("simulate: the static equilibrium solve failed");
  return x;
}

/// What a run holds in memory, in bytes: every per-sample series (the inputs, the probes, the
/// energy, and the optional sensor log, markers and force log, each held twice: as recorded and
/// as written) plus the snapshots' n x S block. The sparse factor is not counted (mesh sizes are
/// bounded by the mesher's element budget).
double run_memory_bytes(const FemModel& model, const SimulateRequest& request, double samples, std::size_t probes,
                        std::size_t imus) {
  const double p = static_cast<double>(model.p());
  double per_sample = 3.0 + p + 1.0 + 3.0 * static_cast<double>(probes) + 1.0;
  if (!request.sensor_log.empty()) per_sample += 6.0 * static_cast<double>(imus) + p + 1.0;
  if (!request.markers.empty()) per_sample += 3.0 * static_cast<double>(request.marker_sites.empty() ? 10 : request.marker_sites.size()) + 1.0;
  if (!request.force_log.empty()) per_sample += 4.0;
  const double snapshots = std::min(static_cast<double>(std::max(0L, request.snapshot_count)), samples);
  return 8.0 * (2.0 * per_sample * samples + snapshots * model.n());
}

/// The band limits must lie below half the sample rate 1 / (2 dt); say which option and which dt.
void check_band_limit(double cutoff_hz, const char* what, double dt) {
  if (cutoff_hz < 0.5 / dt) return;
  std::ostringstream os;
  os << "simulate: the " << what << " " << cutoff_hz << " Hz must be below half the sample rate, 1 / (2 dt) = "
     << 0.5 / dt << " Hz, with dt = " << dt << " s (the robot file's simulation.dt): lower it or make dt smaller";
  throw Error(os.str());
}

}  // namespace

SimulationRecord simulate(const FemModel& model, const InputSeries& inputs,
                          const std::vector<Probe>& probes, const ScenarioOptions& options) {
  check_inputs(model, inputs);
  if (options.snapshot_every < 0)
    throw Error("simulate: snapshot interval must be >= 0, got " +
                std::to_string(options.snapshot_every));
  const auto setup_start = Clock::now();
  SimulationRecord r;
  r.dt = inputs.dt;
  r.inputs = inputs;
  for (const ContactGroup& c : model.contacts) r.contact_names.push_back(c.name);
  for (const Chamber& c : model.chambers) r.chamber_names.push_back(c.name);
  r.probes = probes;

  // Output operator: rows 3i..3i+2 interpolate probe i in its element (MATH.md §10: T_m S_m).
  const int P = static_cast<int>(probes.size());
  std::vector<Eigen::Triplet<double>> triplets;
  for (int i = 0; i < P; ++i) {
    const SparseMatrix Hi = point_interpolation(model, probes[static_cast<std::size_t>(i)].point);
    for (int j = 0; j < Hi.outerSize(); ++j)
      for (SparseMatrix::InnerIterator it(Hi, j); it; ++it)
        triplets.emplace_back(3 * i + static_cast<int>(it.row()), static_cast<int>(it.col()),
                              it.value());
  }
  SparseMatrix H(3 * P, model.n());
  H.setFromTriplets(triplets.begin(), triplets.end());
  // Row-major for the per-sample product: each output row is one short dot product.
  const Eigen::SparseMatrix<double, Eigen::RowMajor> H_rows = H;

  const long N = inputs.steps();
  const long every = options.snapshot_every;
  std::vector<long> snapshot_steps;
  if (every > 0) {
    for (long k = 0; k <= N; k += every) snapshot_steps.push_back(k);
    if (snapshot_steps.back() != N) snapshot_steps.push_back(N);
  }
  r.snapshot_steps = snapshot_steps;
  r.snapshots.resize(model.n(), static_cast<Eigen::Index>(snapshot_steps.size()));
  r.probe_displacement.resize(3 * P, N + 1);
  r.energy.resize(N + 1);

  PmiSimulator sim(model, inputs.contact.front(), inputs.dt);
  // Under gravity the robot is at rest when its record starts: sagged, not in its mesh's shape.
  if (options.start_at_static_equilibrium || model.body_load.size() > 0) {
    const double w = options.start_at_static_equilibrium ? 1.0 : 0.0;
    sim.set_state(static_equilibrium(model, inputs.contact.front(), w * inputs.force.col(0), w * inputs.pressure.col(0)),
                  Eigen::VectorXd::Zero(model.n()));
  }
  r.setup_time_s = seconds_since(setup_start);

  const auto run_start = Clock::now();
  std::size_t next_snapshot = 0;
  Eigen::VectorXd pressure(model.p());
  for (long k = 0; k <= N; ++k) {
    r.energy(k) = sim.energy();
    if (P > 0) r.probe_displacement.col(k).noalias() = H_rows * sim.x();
    if (next_snapshot < snapshot_steps.size() && snapshot_steps[next_snapshot] == k)
      r.snapshots.col(static_cast<Eigen::Index>(next_snapshot++)) = sim.x();
    if (options.observer) options.observer(k, sim);
    if (k == N) break;
    const int contact = inputs.contact[static_cast<std::size_t>(k)];
    if (contact != sim.contact_case()) sim.set_contact_case(contact);
    pressure = inputs.pressure.col(k);
    sim.step(inputs.force.col(k), pressure);
  }
  r.wall_time_s = seconds_since(run_start);
  return r;
}

std::vector<std::filesystem::path> write_simulation(const FemModel& model,
                                                    const SimulationRecord& r,
                                                    const std::filesystem::path& dir,
                                                    const std::string& robot_name, bool vtu) {
  const long N = r.steps();
  const int P = static_cast<int>(r.probes.size());
  if (r.probe_displacement.rows() != 3 * P || r.probe_displacement.cols() != N + 1 ||
      r.energy.size() != N + 1 || r.inputs.pressure.rows() != model.p() ||
      r.snapshots.cols() != static_cast<Eigen::Index>(r.snapshot_steps.size()) ||
      (r.snapshots.cols() > 0 && r.snapshots.rows() != model.n()))
    throw Error("simulate: the record does not match the model or is inconsistent");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("simulate: cannot create " + dir.string() + ": " + ec.message());
  for (const char* f : {"timeseries.csv", "scenario.json", "snapshots.bin", "snapshots.pvd", "snapshots"})
    detail::check_inside(dir, dir / f, "simulate");
  // An earlier run's snapshots would be mistaken for this one's: remove them (only the files
  // this function writes, by name).
  for (const char* f : {"snapshots.bin", "snapshots.pvd"}) std::filesystem::remove(dir / f, ec);
  for (auto it = std::filesystem::directory_iterator(dir / "snapshots", ec); !ec && it != std::filesystem::directory_iterator();
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind("step_", 0) == 0 && it->path().extension() == ".vtu") std::filesystem::remove(it->path(), ec);
  }
  ec.clear();
  std::vector<std::filesystem::path> files;

  // ---- timeseries.csv: one row per sample k = 0..N ----
  std::string csv = "step,time_s,contact,fx_N,fy_N,fz_N";
  // (Appending ',' separately: GCC 12 warns falsely (-Wrestrict) on "," + std::string.)
  for (const std::string& c : r.chamber_names) {
    csv += ',';
    csv += csv_field("p_" + c + "_Pa");
  }
  csv += ",energy_J";
  for (const Probe& p : r.probes)
    for (const char* axis : {"_ux_m", "_uy_m", "_uz_m"}) {
      csv += ',';
      csv += csv_field(p.name + axis);
    }
  csv += '\n';
  csv.reserve(csv.size() + static_cast<std::size_t>(N + 1) * (60 + 24 * (4 + model.p() + 3 * P)));
  for (long k = 0; k <= N; ++k) {
    detail::append_number(csv, k);
    csv += ',';
    detail::append_number(csv, r.inputs.time(k));
    csv += ',';
    csv += csv_field(contact_label(r, r.inputs.contact[static_cast<std::size_t>(k)]));
    for (int c = 0; c < 3; ++c) {
      csv += ',';
      detail::append_number(csv, r.inputs.force(c, k));
    }
    for (int c = 0; c < model.p(); ++c) {
      csv += ',';
      detail::append_number(csv, r.inputs.pressure(c, k));
    }
    csv += ',';
    detail::append_number(csv, r.energy(k));
    for (int i = 0; i < 3 * P; ++i) {
      csv += ',';
      detail::append_number(csv, r.probe_displacement(i, k));
    }
    csv += '\n';
  }
  files.push_back(dir / "timeseries.csv");
  write_file(files.back(), csv);

  // ---- snapshots: binary, and VTU + PVD for ParaView ----
  const Eigen::Index S = r.snapshots.cols();
  const int nodes = model.mesh.node_count();
  nlohmann::json snapshot_files = nlohmann::json::array();
  if (S > 0) {
    static_assert(std::endian::native == std::endian::little,
                  "snapshots.bin is little-endian float64; add a byte swap for this platform");
    std::string bin;
    bin.resize(static_cast<std::size_t>(S) * static_cast<std::size_t>(nodes) * 3 * sizeof(double));
    std::vector<PvdEntry> entries;
    const int width = std::max(6, static_cast<int>(std::to_string(N).size()));
    if (vtu) {
      std::filesystem::create_directories(dir / "snapshots", ec);
      if (ec) throw Error("simulate: cannot create " + (dir / "snapshots").string() + ": " +
                          ec.message());
    }
    for (Eigen::Index s = 0; s < S; ++s) {
      const Eigen::Matrix3Xd u = nodal_displacement(model, r.snapshots.col(s));
      std::memcpy(bin.data() + static_cast<std::size_t>(s) * nodes * 3 * sizeof(double), u.data(),
                  static_cast<std::size_t>(nodes) * 3 * sizeof(double));
      if (vtu) {
        const std::string name =
            "snapshots/step_" + zero_padded(r.snapshot_steps[static_cast<std::size_t>(s)], width) +
            ".vtu";
        write_vtu(dir / name, model.mesh, {VtuField{"displacement", u}});
        entries.push_back({r.inputs.time(r.snapshot_steps[static_cast<std::size_t>(s)]), name});
        snapshot_files.push_back(name);
        files.push_back(dir / name);
      }
    }
    files.push_back(dir / "snapshots.bin");
    write_file(files.back(), bin);
    if (vtu) {
      files.push_back(dir / "snapshots.pvd");
      write_pvd(files.back(), entries);
    }
  }

  // ---- scenario.json: what the files hold ----
  using nlohmann::json;
  json probes = json::array();
  for (const Probe& p : r.probes)
    probes.push_back({{"name", p.name},
                      {"point", {p.point.x(), p.point.y(), p.point.z()}},
                      {"columns", {p.name + "_ux_m", p.name + "_uy_m", p.name + "_uz_m"}}});
  json snapshot_times = json::array();
  for (long k : r.snapshot_steps) snapshot_times.push_back(r.inputs.time(k));
  json j;
  j["format"] = "proprio-simulation";
  j["version"] = 1;
  j["robot"] = robot_name;
  j["scheme"] = "PMI (MATH.md section 2), from rest; sample k at t = k dt, input k applied from t_k to t_k+1";
  j["dt"] = r.dt;
  j["steps"] = N;
  j["duration"] = r.inputs.time(N);
  j["n"] = model.n();
  j["node_count"] = nodes;
  j["element"] = model.mesh.element == ElementType::tet4 ? "tet4" : "tet10";
  j["contacts"] = r.contact_names;
  j["chambers"] = r.chamber_names;
  j["probes"] = std::move(probes);
  if (r.generator) j["inputs"] = options_json(*r.generator, r);
  j["snapshots"] = {{"count", S},
                    {"steps", r.snapshot_steps},
                    {"times", snapshot_times},
                    {"binary", S > 0 ? json("snapshots.bin") : json(nullptr)},
                    {"binary_layout",
                     "little-endian float64, snapshot-major, then node, then component: "
                     "value (s, node, c) at index (s * node_count + node) * 3 + c, metres, "
                     "clamped nodes 0"},
                    {"vtu", snapshot_files},
                    {"pvd", (S > 0 && vtu) ? json("snapshots.pvd") : json(nullptr)}};
  j["timeseries"] = "timeseries.csv";
  j["timing"] = {{"setup_s", r.setup_time_s},
                 {"stepping_s", r.wall_time_s},
                 {"step_us", N > 0 ? 1e6 * r.wall_time_s / static_cast<double>(N) : 0.0}};
  files.push_back(dir / "scenario.json");
  write_file(files.back(), j.dump(1) + "\n");
  return files;
}

SimulateEstimate estimate_simulation(const RobotSpec& robot, const FemModel& model, const SimulateRequest& request) {
  const double dt = request.dt > 0.0 ? request.dt : model.dt;
  if (!(dt > 0.0) || !std::isfinite(dt)) throw Error("simulate: the time step must be a finite number > 0 s");
  SimulateEstimate e;
  e.steps = std::max(1.0, std::round(request.inputs.duration / dt));
  e.bytes = run_memory_bytes(model, request, e.steps + 1.0, robot.sensors.imus.size() + request.probes.size(),
                             robot.sensors.imus.size());
  e.nonzeros = model.K_factor()->factor_nonzeros() + static_cast<double>(model.K.nonZeros());
  e.seconds = e.steps * (kPmiStepSeconds + kPmiSecondsPerNonzero * e.nonzeros);
  return e;
}

SimulateSummary simulate_to_directory(const RobotSpec& robot, const FemModel& model,
                                      SimulateRequest request, const std::filesystem::path& dir) {
  RandomInputOptions inputs = request.inputs;
  inputs.dt = request.dt > 0.0 ? request.dt : model.dt;
  const int cases = static_cast<int>(model.contacts.size());
  if (inputs.contact_schedule.empty()) {
    if (cases == 0)
      inputs.contact_schedule = {-1};
    else if (inputs.switch_period > 0.0)
      for (int c = 0; c < cases; ++c) inputs.contact_schedule.push_back(c);
    else
      inputs.contact_schedule = {0};
  }
  check_band_limit(inputs.force_cutoff_hz, "force band limit (--force-cutoff)", inputs.dt);
  check_band_limit(inputs.pressure_cutoff_hz, "pressure band limit (--pressure-cutoff)", inputs.dt);
  if (inputs.force_highpass_hz >= inputs.force_cutoff_hz)
    throw Error("simulate: the force's high-pass frequency (--force-highpass) " + detail::number_text(inputs.force_highpass_hz) +
                " Hz must be below its band limit (--force-cutoff) " + detail::number_text(inputs.force_cutoff_hz) + " Hz");
  const SimulateEstimate estimate = estimate_simulation(robot, model, request);
  if (estimate.bytes > request.max_bytes || estimate.seconds > request.max_seconds) {
    std::ostringstream os;
    os.precision(3);
    os << "simulate: a duration of " << inputs.duration << " s at dt = " << inputs.dt << " s is " << estimate.steps
       << " PMI steps on " << model.n() << " dof, about " << estimate.seconds << " s and " << estimate.bytes / 1e9
       << " GB; the limits are " << request.max_seconds << " s (--max-time) and " << request.max_bytes / 1e9
       << " GB (--max-memory) (docs/simulate-output.md, \"Limits\"): make the duration (--duration) shorter or raise "
       << (estimate.seconds <= request.max_seconds ? "--max-memory"
           : estimate.bytes <= request.max_bytes   ? "--max-time"
                                                   : "--max-time and --max-memory");
    throw Error(os.str());
  }
  if (inputs.force_rms == 0.0)
    inputs.force_rms = auto_force_rms(model, inputs.contact_schedule, request.displacement_fraction);

  std::vector<Probe> probes;
  for (const ImuSpec& imu : robot.sensors.imus) probes.push_back({imu.name, imu.at});
  probes.insert(probes.end(), request.probes.begin(), request.probes.end());

  const RandomInputs generator(inputs);
  const InputSeries series = generator.generate(model.p());
  ScenarioOptions options;
  if (request.snapshot_count > 0)
    options.snapshot_every = std::max<long>(
        1, static_cast<long>(std::ceil(static_cast<double>(series.steps()) /
                                       static_cast<double>(request.snapshot_count))));
  // The raw IMU log: each sample's readings from the state and the acceleration (v_k - v_{k-1}) / dt
  // (the PMI step's mean acceleration over the interval; 0 at the first sample, which starts at rest).
  SensorLog log;
  std::optional<ImuSynthesizer> synth;
  std::function<void(long, const PmiSimulator&)> imu_observer, marker_observer;
  if (!request.sensor_log.empty()) {
    std::vector<ImuPlate> plates;
    for (const ImuSpec& imu : robot.sensors.imus) {
      plates.push_back(make_plate(model, imu.name, imu.at));
      log.imus.push_back(imu.name);
    }
    for (const Chamber& c : model.chambers) log.chambers.push_back(c.name);  // the robot file's, in its order
    if (robot.gravity)
      synth.emplace(model, std::move(plates), request.imu_noise, inputs.seed + 1, *robot.gravity);
    else
      synth.emplace(model, std::move(plates), request.imu_noise, inputs.seed + 1);
    const Eigen::Index m = static_cast<Eigen::Index>(log.imus.size()), ns = series.steps() + 1;
    log.accel.resize(3 * m, ns);
    log.gyro.resize(3 * m, ns);
    log.pressure = series.pressure;
    log.t.resize(static_cast<std::size_t>(ns));
    imu_observer = [&, m, v_prev = Eigen::VectorXd(Eigen::VectorXd::Zero(model.n())),
                        a = Eigen::VectorXd(model.n()), readings = std::vector<ImuReading>()](long k, const PmiSimulator& sim) mutable {
      if (k == 0) a.setZero();
      else a = (sim.v() - v_prev) / sim.dt();
      v_prev = sim.v();
      synth->sample(sim.x(), sim.v(), a, readings);
      for (Eigen::Index i = 0; i < m; ++i) {
        log.accel.col(k).segment<3>(3 * i) = readings[static_cast<std::size_t>(i)].accel;
        log.gyro.col(k).segment<3>(3 * i) = readings[static_cast<std::size_t>(i)].gyro;
      }
      log.t[static_cast<std::size_t>(k)] = series.time(k);
    };
  }
  // Markers: site + T_m S_m x + noise at every sample, in the model's frame.
  MarkerRecord markers;
  std::vector<MarkerSite> sites = request.marker_sites;
  if (!request.markers.empty()) {
    if (!(request.marker_noise >= 0.0) || !std::isfinite(request.marker_noise))
      throw Error("simulate: the marker noise must be a finite standard deviation >= 0 (m)");
    if (!(request.marker_missing >= 0.0 && request.marker_missing < 1.0))
      throw Error("simulate: the fraction of missing marker cells must lie in [0, 1)");
    if (!std::isfinite(request.marker_rate)) throw Error("simulate: the marker rate must be finite");
    if (sites.empty()) sites = spread_marker_sites(model, 10);
    const SparseMatrix T = marker_operator(model, sites, -1.0);
    const Eigen::Index nm = static_cast<Eigen::Index>(sites.size()), ns = series.steps() + 1;
    Eigen::VectorXd rest(3 * nm);
    for (Eigen::Index j = 0; j < nm; ++j) {
      rest.segment<3>(3 * j) = sites[static_cast<std::size_t>(j)].at;
      markers.markers.push_back(sites[static_cast<std::size_t>(j)].name);
    }
    const long every = request.marker_rate > 0.0 ? std::max(1L, std::lround(1.0 / (request.marker_rate * series.dt))) : 1;
    const Eigen::Index frames = (ns - 1) / every + 1;
    markers.positions.resize(3 * nm, frames);
    markers.t.resize(static_cast<std::size_t>(frames));
    const Eigen::Matrix3d Rt = request.camera_to_model.rotation.transpose();
    const Eigen::Vector3d t = request.camera_to_model.translation;
    marker_observer = [&, T, rest, every, Rt, t, rng = std::mt19937_64(inputs.seed + 2),
                       normal = std::normal_distribution<double>(0.0, 1.0),
                       uniform = std::uniform_real_distribution<double>(0.0, 1.0)](long k, const PmiSimulator& sim) mutable {
      if (k % every != 0) return;
      const Eigen::Index f = k / every;
      const Eigen::VectorXd p = rest + T * sim.x();
      for (Eigen::Index j = 0; j < nm; ++j) {
        Eigen::Vector3d c = Rt * (p.segment<3>(3 * j) - t);
        for (int i = 0; i < 3; ++i) c[i] += request.marker_noise * normal(rng);
        if (request.marker_missing > 0.0 && uniform(rng) < request.marker_missing) c.setConstant(std::nan(""));
        markers.positions.block<3, 1>(3 * j, f) = c;
      }
      markers.t[static_cast<std::size_t>(f)] = series.time(k);
    };
  }
  if (imu_observer || marker_observer)
    options.observer = [&](long k, const PmiSimulator& sim) {
      if (imu_observer) imu_observer(k, sim);
      if (marker_observer) marker_observer(k, sim);
    };
  SimulationRecord record = simulate(model, series, probes, options);
  if (!record.probe_displacement.allFinite() || !record.energy.allFinite())
    throw Error("simulate: the motion is not finite: the inputs are beyond what double precision holds "
                "(make --force-rms or --pressure-max smaller); nothing was written");
  record.generator = inputs;

  SimulateSummary summary;
  summary.dir = dir;
  summary.camera_to_model = request.camera_to_model;
  summary.files = write_simulation(model, record, dir, robot.name, request.vtu);
  if (!request.sensor_log.empty()) {
    write_sensor_log(request.sensor_log, log);
    summary.files.push_back(request.sensor_log);
  }
  if (!request.markers.empty()) {
    write_markers(request.markers, markers);
    std::filesystem::path site_file = request.markers;
    site_file += ".sites";
    write_marker_sites(site_file, sites);
    summary.files.push_back(request.markers);
    summary.files.push_back(site_file);
  }
  if (!request.force_log.empty()) {
    ForceLog force;
    for (long k = 0; k <= series.steps(); ++k) force.t.push_back(series.time(k));
    force.force = series.force;
    force.contact_case = series.contact;  // the case each sample's force presses (-1: none)
    write_force_log(request.force_log, force);
    summary.files.push_back(request.force_log);
  }
  summary.estimate = estimate;
  summary.steps = record.steps();
  summary.n = model.n();
  summary.dt = record.dt;
  summary.force_rms = inputs.force_rms;
  for (int i = 0; i < static_cast<int>(probes.size()); ++i)
    summary.max_probe_displacement =
        std::max(summary.max_probe_displacement,
                 record.probe_displacement.middleRows(3 * i, 3).colwise().norm().maxCoeff());
  summary.final_energy = record.energy(record.energy.size() - 1);
  summary.setup_time_s = record.setup_time_s;
  summary.wall_time_s = record.wall_time_s;
  summary.step_time_us =
      summary.steps > 0 ? 1e6 * record.wall_time_s / static_cast<double>(summary.steps) : 0.0;
  return summary;
}

RigidTransform random_camera(double angle_deg, double distance_m, std::uint64_t seed) {
  if (!std::isfinite(angle_deg) || !std::isfinite(distance_m) || distance_m < 0.0)
    throw Error("simulate: the camera's angle and distance must be finite, the distance >= 0");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto direction = [&] {
    Eigen::Vector3d d;
    do d = normal_vector3(normal, rng);
    while (!(d.norm() > 1e-9));
    return Eigen::Vector3d(d.normalized());
  };
  RigidTransform c;
  c.rotation = Eigen::AngleAxisd(angle_deg * std::numbers::pi / 180.0, direction()).toRotationMatrix();
  c.translation = distance_m * direction();
  return c;
}

}  // namespace proprio::codegen
