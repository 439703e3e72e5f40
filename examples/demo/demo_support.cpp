// The offline half of proprio-demo: robot runs, ground truth, metrics, figures, VTU series.
// The metrics are defined in docs/demo.md; each is computed from the run.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>

#include "demo.hpp"
#include "proprio/codegen/emit.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/vtu.hpp"
#include "proprio/detail/common.hpp"

namespace proprio::demo {

RobotRun load_robot_run(const std::filesystem::path& file, const std::vector<std::string>& cases) {
  RobotRun run;
  run.file = file;
  run.model = codegen::load_model(file, &run.spec, codegen::show_progress);
  run.source_hash = codegen::source_hash(file);
  codegen::RobotReductionOptions options = codegen::robot_reduction_options(run.spec);
  options.cases = cases;
  options.compute_errors = false;  // `proprio reduce` reports them; the demo measures the estimators
  const codegen::ReductionResult reduced = codegen::reduce_robot(run.model, options, [&](std::string_view stage, double x) {
    codegen::show_progress(run.spec.name + ": " + std::string(stage) + " " + std::to_string(static_cast<int>(100 * x)) + "%");
  });
  codegen::show_progress(run.spec.name + ": disturbance spaces K^-1 A_e");
  const auto K = run.model.K_factor();  // the reduction's factor, made once per robot
  for (const auto& m : reduced.models) {
    run.reduced[m.name] = m;
    const Eigen::MatrixXd Ae(run.model.contacts.at(static_cast<std::size_t>(run.model.contact_index(m.name))).A_e);
    run.Phi[m.name] = K->solve(Ae);
  }
  codegen::show_progress("");
  return run;
}

void check_generated_is_current(const RobotRun& run, const std::string& generated_hash, int generated_n,
                                const std::string& case_name, const Eigen::MatrixXd& U1_out,
                                const std::vector<int>& output_nodes) {
  const std::string fix = " Regenerate the committed headers: proprio generate " + run.file.string() +
                          " --out generated --no-full (docs/codegen.md).";
  if (generated_hash != run.source_hash)
    throw codegen::Error("generated/proprio/robots/" + run.spec.name + " was made from another version of " +
                         run.file.filename().string() + " (" + generated_hash + ", the file is " + run.source_hash + ")." + fix);
  if (generated_n != run.model.n())
    throw codegen::Error("generated/proprio/robots/" + run.spec.name + " has n = " + std::to_string(generated_n) +
                         " free dofs, the mesh made here has " + std::to_string(run.model.n()) + " (another gmsh version?)." + fix);
  const codegen::ReducedModel& m = run.reduced.at(case_name);
  if (U1_out.cols() != m.r)
    throw codegen::Error("generated case " + case_name + " has r = " + std::to_string(U1_out.cols()) + ", the reduction gives " +
                         std::to_string(m.r) + "." + fix);
  Eigen::MatrixXd rows(U1_out.rows(), m.r);
  for (std::size_t o = 0; o < output_nodes.size(); ++o)
    for (int c = 0; c < 3; ++c) {
      const int i = free_dof(run.model, output_nodes[o], c);
      rows.row(3 * static_cast<Eigen::Index>(o) + c) = i < 0 ? Eigen::RowVectorXd::Zero(m.r) : Eigen::RowVectorXd(m.U1.row(i));
    }
  const double diff = (rows - U1_out).norm() / std::max(U1_out.norm(), 1e-300);
  if (!(diff <= 1e-6))
    throw codegen::Error("generated case " + case_name + " does not match this generator's reduction (relative difference " +
                         std::to_string(diff) + " of U_1 at the output nodes)." + fix);
}

int free_dof(const codegen::FemModel& model, int node, int c) {
  return model.free_of_global.at(static_cast<std::size_t>(3 * node + c));
}

int nearest_node(const codegen::FemModel& model, const Eigen::Vector3d& point) {
  Eigen::Index best = 0;
  (model.mesh.nodes.colwise() - point).colwise().squaredNorm().minCoeff(&best);
  return static_cast<int>(best);
}

std::vector<codegen::ImuPlate> plates_from_nodes(const codegen::FemModel& model,
                                                 const std::vector<std::array<int, 3>>& nodes,
                                                 const std::vector<std::string>& names) {
  std::vector<codegen::ImuPlate> plates;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    codegen::ImuPlate p;
    p.name = names.at(i);
    p.nodes = nodes[i];
    const auto x = [&](int k) { return Eigen::Vector3d(model.mesh.nodes.col(nodes[i][static_cast<std::size_t>(k)])); };
    p.site = (x(0) + x(1) + x(2)) / 3.0;
    p.p_ij = x(0) - x(1);
    p.p_jk = x(1) - x(2);
    plates.push_back(p);
  }
  return plates;
}

Eigen::Vector3d node_displacement(const codegen::FemModel& model, int node, const Eigen::VectorXd& x) {
  Eigen::Vector3d u;
  for (int c = 0; c < 3; ++c) {
    const int i = free_dof(model, node, c);
    u[c] = i < 0 ? 0.0 : x[i];
  }
  return u;
}

void run_ground_truth(const codegen::FemModel& model, const codegen::InputSeries& inputs,
                      const std::function<void(long, const Eigen::VectorXd&, const Eigen::VectorXd&,
                                               const Eigen::VectorXd&)>& observer,
                      bool from_static_equilibrium) {
  Eigen::VectorXd v_prev = Eigen::VectorXd::Zero(model.n()), a(model.n());
  codegen::ScenarioOptions options;
  options.start_at_static_equilibrium = from_static_equilibrium;
  options.observer = [&](long k, const codegen::PmiSimulator& sim) {
    if (k == 0) a.setZero();
    else a = (sim.v() - v_prev) / sim.dt();
    v_prev = sim.v();
    observer(k, sim.x(), sim.v(), a);
  };
  codegen::simulate(model, inputs, {}, options);
}

// ---- metrics --------------------------------------------------------------------------------

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::string fmt(double v, int digits) {
  std::ostringstream s;
  s << std::setprecision(digits) << v;
  return s.str();
}

std::vector<double> component(const std::vector<Eigen::Vector3d>& v, int c, double scale) {
  std::vector<double> out;
  out.reserve(v.size());
  for (const auto& e : v) out.push_back(scale * e[c]);
  return out;
}

nlohmann::json force_metrics(const std::vector<Eigen::Vector3d>& truth, const std::vector<Eigen::Vector3d>& est,
                             const Eigen::MatrixXd& observable, double dt, double settle_s) {
  if (observable.cols() == 0)  // an error of 0 over no direction would read as a perfect estimate
    throw codegen::Error("no contact-force direction is visible above the IMU noise at this input amplitude: no force error to report");
  const Eigen::Matrix3d P = observable * observable.transpose();  // orthonormal basis: projector
  const std::size_t k0 = static_cast<std::size_t>(std::ceil(settle_s / dt - 1e-9));
  std::vector<Eigen::Vector3d> pt(truth.size()), pe(est.size());  // projected once, used by every lag below
  for (std::size_t k = 0; k < truth.size(); ++k) pt[k] = P * truth[k], pe[k] = P * est[k];
  Eigen::Array3d err2 = Eigen::Array3d::Zero(), ref2 = Eigen::Array3d::Zero();
  std::size_t count = 0;
  for (std::size_t k = k0; k < truth.size(); ++k) {
    err2 += (pe[k] - pt[k]).array().square();
    ref2 += pt[k].array().square();
    ++count;
  }
  // delay: the lag (0..300 ms) that minimises the mean squared difference of the estimate lag
  // samples later from the truth, over one window for every lag (a window that shrinks with the
  // lag, or an unnormalised correlation, drifts to the search bound on a slow force)
  const long max_lag = std::min<long>(std::lround(0.3 / dt), static_cast<long>(truth.size() - k0) / 2);
  long best_lag = 0;
  double best = 1e300;
  for (long lag = 0; lag <= max_lag; ++lag) {
    double e = 0.0;
    for (std::size_t k = k0; k + static_cast<std::size_t>(max_lag) < truth.size(); ++k)
      e += (pe[k + static_cast<std::size_t>(lag)] - pt[k]).squaredNorm();
    if (e < best) best = e, best_lag = lag;
  }
  nlohmann::json per_axis = nlohmann::json::object();
  const char* axes[3] = {"x", "y", "z"};
  for (int c = 0; c < 3; ++c)
    per_axis[axes[c]] = ref2[c] > 0.0 ? nlohmann::json(std::sqrt(err2[c] / ref2[c])) : nlohmann::json(nullptr);
  return {{"force_rel_rms_error", {{"total", std::sqrt(err2.sum() / std::max(ref2.sum(), 1e-300))}, {"per_axis", per_axis}}},
          {"force_rms_error_n", std::sqrt(err2.sum() / static_cast<double>(std::max<std::size_t>(1, count)))},
          {"force_rms_n", std::sqrt(ref2.sum() / static_cast<double>(std::max<std::size_t>(1, count)))},
          {"force_delay_ms", 1e3 * static_cast<double>(best_lag) * dt},
          {"observable_force_directions", observable.cols()}};
}

nlohmann::json nis_metrics(const Trace& trace, int dimension, double settle_s) {
  const double lo = detail::chi_square_quantile(dimension, 0.025), hi = detail::chi_square_quantile(dimension, 0.975);
  double sum = 0.0;
  long count = 0, inside = 0;
  for (std::size_t k = 0; k < trace.nis.size() && k < trace.t.size(); ++k) {
    if (trace.t[k] < settle_s) continue;
    sum += trace.nis[k];
    ++count;
    if (trace.nis[k] >= lo && trace.nis[k] <= hi) ++inside;
  }
  if (count == 0) throw codegen::Error("NIS metrics: no sample after the settling time");
  return {{"nis_mean", sum / static_cast<double>(count)}, {"nis_dimension", dimension},
          {"nis_in_95_band_fraction", static_cast<double>(inside) / static_cast<double>(count)}};
}

nlohmann::json shape_metrics(const Trace& trace, int nodes, double settle_s, bool projected) {
  const auto& err = projected ? trace.shape_err2_projected : trace.shape_err2;
  const std::size_t k0 = static_cast<std::size_t>(std::ceil(settle_s / trace.dt - 1e-9));
  double e = 0.0, n = 0.0;
  std::size_t count = 0;
  for (std::size_t k = k0; k < err.size(); ++k, ++count) e += err[k], n += trace.shape_norm2[k];
  return {{"shape_rel_rms_error", std::sqrt(e / std::max(n, 1e-300))},
          {"shape_rms_error_m", std::sqrt(e / static_cast<double>(std::max<std::size_t>(1, count) * static_cast<std::size_t>(nodes)))},
          {"shape_rms_m", std::sqrt(n / static_cast<double>(std::max<std::size_t>(1, count) * static_cast<std::size_t>(nodes)))}};
}

nlohmann::json identification_metrics(const Trace& trace, double grace_s) {
  const std::size_t grace = static_cast<std::size_t>(std::lround(grace_s / trace.dt));
  std::size_t counted = 0, right = 0, changes = 0;
  double latency_sum = 0.0;
  std::size_t since = 0, change_at = 0;
  bool waiting = false;
  for (std::size_t k = 0; k < trace.case_true.size(); ++k) {
    if (k > 0 && trace.case_true[k] != trace.case_true[k - 1]) {
      since = 0, change_at = k, waiting = true, ++changes;
    }
    if (waiting && trace.case_est[k] == trace.case_true[k]) {
      latency_sum += static_cast<double>(k - change_at) * trace.dt;
      waiting = false;
    }
    if (k > 0 && since >= grace && trace.case_true[k] >= 0) {
      ++counted;
      if (trace.case_est[k] == trace.case_true[k]) ++right;
    }
    ++since;
  }
  // a change never identified counts with the time to the end of the run
  if (waiting) latency_sum += static_cast<double>(trace.case_true.size() - change_at) * trace.dt;
  return {{"case_identification_accuracy", counted ? static_cast<double>(right) / static_cast<double>(counted) : 0.0},
          {"switch_latency_ms", changes ? 1e3 * latency_sum / static_cast<double>(changes) : 0.0},
          {"contact_changes", changes},
          {"identification_grace_ms", 1e3 * grace_s}};
}

// ---- VTU ------------------------------------------------------------------------------------

ShapeSeries::ShapeSeries(const codegen::FemModel& model, std::filesystem::path dir, std::string stem)
    : model_(model), dir_(std::move(dir)), stem_(std::move(stem)) {
  std::filesystem::create_directories(dir_ / stem_);
}

void ShapeSeries::add(double t, long k, const Eigen::VectorXd& x_true, const Eigen::VectorXd& x_est) {
  std::ostringstream name;
  name << stem_ << "/step_" << std::setw(6) << std::setfill('0') << k << ".vtu";
  codegen::write_vtu(dir_ / name.str(), model_.mesh,
                     {{"true_displacement", codegen::nodal_displacement(model_, x_true)},
                      {"estimated_displacement", codegen::nodal_displacement(model_, x_est)},
                      {"error", codegen::nodal_displacement(model_, x_est - x_true)}});
  entries_.push_back({t, name.str()});
}

std::filesystem::path ShapeSeries::finish() {
  const std::filesystem::path pvd = dir_ / (stem_ + ".pvd");
  codegen::write_pvd(pvd, entries_);
  return pvd;
}

Seeds Seeds::from(std::uint64_t n, int cases, int dwells) {
  std::mt19937_64 rng(n);
  Seeds s;
  s.seed = n;
  for (std::uint64_t* v : {&s.bar_static_inputs, &s.bar_static_imu, &s.bar_moving_inputs, &s.bar_moving_imu,
                           &s.pneunet_inputs, &s.pneunet_imu, &s.pneunet_pressure})
    *v = rng();
  // Reduction modulo the count, not std::uniform_int_distribution: the same schedule on every
  // standard library (the bias, below 1e-18, does not matter here).
  s.schedule.clear();
  for (int d = 0; d < dwells; ++d) {
    const int previous = s.schedule.empty() ? -1 : s.schedule.back();
    int c = static_cast<int>(rng() % static_cast<std::uint64_t>(previous < 0 ? cases : cases - 1));
    if (previous >= 0 && c >= previous) ++c;  // skip the segment the load is on
    s.schedule.push_back(c);
  }
  return s;
}

nlohmann::json Seeds::to_json() const {
  return {{"seed", seed ? nlohmann::json(*seed) : nlohmann::json(nullptr)},
          {"bar_static", {{"inputs", bar_static_inputs}, {"imu", bar_static_imu}}},
          {"bar_moving_contact", {{"inputs", bar_moving_inputs}, {"imu", bar_moving_imu}, {"schedule", schedule}}},
          {"pneunet_kalman", {{"inputs", pneunet_inputs}, {"imu", pneunet_imu}, {"pressure_noise", pneunet_pressure}}}};
}

}  // namespace proprio::demo
