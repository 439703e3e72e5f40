// Material identification (thesis chapter 5, MATH.md §10): the stages, identifiability, the report
// and the identified robot file. The models and the Ceres fit: marker_fit.hpp.
#include "proprio/codegen/identify.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <tuple>
#include <utility>
#include <vector>

#include "io/number_text.hpp"
#include "marker_fit.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/modes.hpp"

namespace proprio::codegen {

using identify_detail::kParameters;
using identify_detail::Theta;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// A marker site farther than this from the body is refused by name (marker_operator()).
constexpr double kMaxSiteDistance = 2e-3;
/// The start's scan over the time scale sqrt(rho / E) (time_scale_start()): a factor 2.5 either
/// way, as far as a start 60 % wrong in both E and rho puts it (E 2.5 times the truth, rho 1 / 2.5
/// of it, or the reverse), in steps of 1 %.
constexpr double kTimeScaleSpan = 0.92, kTimeScaleStep = 0.01;

/// A value given for parameter i (--fix) within the robot file's limits (robot.hpp, `limits`).
void check_value(int i, const std::string& name, double v) {
  static constexpr double lo[] = {limits::youngs_min, limits::poisson_min, limits::density_min, 0.0, 0.0};
  static constexpr double hi[] = {limits::youngs_max, limits::poisson_max, limits::density_max, limits::rayleigh_mass_max,
                                  limits::rayleigh_stiffness_max};
  if (!(std::isfinite(v) && v >= lo[i] && v <= hi[i]))
    throw Error("--fix " + name + "=" + detail::number_text(v) + ": must lie in [" + detail::number_text(lo[i]) + ", " +
                detail::number_text(hi[i]) + "], the robot file's limits (docs/robot-file.md, \"Limits\")");
}

int parameter_index(const std::string& name) {
  const auto& names = identified_parameter_names();
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw Error("unknown parameter '" + name + "' (the parameters: " + list + ")");
}

/// B = [A_e of the force's contact case (or zero), B_p]: n x (3 + p), the inputs' load matrix.
SparseMatrix input_matrix(const FemModel& model, const IdentificationRecord& record) {
  if (record.force) return model.input_matrix(model.contact_index(record.force_case));
  SparseMatrix B(model.n(), 3 + model.p());
  B.reserve(model.B_p.nonZeros());
  for (int j = 0; j < 3; ++j) B.startVec(j);
  for (int j = 0; j < model.p(); ++j) {
    B.startVec(3 + j);
    for (SparseMatrix::InnerIterator it(model.B_p, j); it; ++it) B.insertBack(it.row(), 3 + j) = it.value();
  }
  B.finalize();
  return B;
}

/// The standard deviation relative to the value (of ln E, ln rho: itself). A damping coefficient
/// may rightly come out zero, at its bound: it is then measured against its prior instead.
double relative_std(const Theta& theta, const Theta& prior, const Eigen::Matrix<double, kParameters, kParameters>& cov,
                    int i) {
  const double sd = std::sqrt(std::max(cov(i, i), 0.0));
  if (identify_detail::logarithmic(i)) return sd;
  return sd / std::max(std::abs(theta[i]), i >= 3 ? std::abs(prior[i]) : 0.0);
}

/// The `count` lowest modes of `material` (its K_1(nu), M_1 from `basis`): omega_i = sqrt(E lambda_i /
/// rho) and the Rayleigh damping ratio zeta_i = alpha / (2 omega_i) + beta omega_i / 2.
std::vector<ModalDamping> modal_damping_of(const MaterialBasis& basis, const Material& material, int count) {
  ModeSolver modes(basis.K(1.0, material.poisson_ratio), basis.M_1);
  const Modes& found = modes.grow(std::min<int>(count, static_cast<int>(basis.M_1.rows()) - 1));
  std::vector<ModalDamping> out;
  for (Eigen::Index i = 0; i < std::min<Eigen::Index>(count, found.eigenvalues.size()); ++i) {
    const double w = std::sqrt(material.youngs_modulus * found.eigenvalues[i] / material.density);
    out.push_back({w / (2.0 * std::numbers::pi), material.rayleigh_mass / (2.0 * w) + material.rayleigh_stiffness * w / 2.0});
  }
  return out;
}

/// The largest value a held Rayleigh coefficient (i = 3: alpha, 4: beta) may have when the record
/// informs only the first mode's damping ratio zeta_1 = alpha / (2 omega_1) + beta omega_1 / 2: with
/// both coefficients >= 0 the held one lies in [0, 2 omega_1 zeta_1] (alpha) or [0, 2 zeta_1 / omega_1] (beta).
double held_damping_max(int i, const ModalDamping& first) {
  const double w = 2.0 * std::numbers::pi * first.frequency_hz;
  return i == 3 ? 2.0 * w * first.damping_ratio : 2.0 * first.damping_ratio / w;
}

/// theta_i +- 1.96 standard deviations from `cov`, in the parameter's units (E, rho from their logarithms).
std::pair<double, double> interval95(const Theta& theta, const Eigen::Matrix<double, kParameters, kParameters>& cov, int i) {
  const double sd = std::sqrt(std::max(cov(i, i), 0.0));
  if (identify_detail::logarithmic(i)) return {std::exp(theta[i] - 1.96 * sd), std::exp(theta[i] + 1.96 * sd)};
  return {theta[i] - 1.96 * sd, theta[i] + 1.96 * sd};
}

}  // namespace

const std::vector<std::string>& identified_parameter_names() {
  static const std::vector<std::string> names{"youngs_modulus", "poisson_ratio", "density", "rayleigh_mass",
                                              "rayleigh_stiffness"};
  return names;
}

IdentifyStage parse_identify_stage(const std::string& text) {
  if (text == "static") return IdentifyStage::static_only;
  if (text == "dynamic") return IdentifyStage::dynamic_only;
  if (text == "both") return IdentifyStage::both;
  throw Error("--stage " + text + ": must be static, dynamic or both");
}

IdentificationResult identify(const RobotSpec& robot, const FemModel& model, const IdentificationRecord& record,
                              const IdentifyOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (!(options.identifiable_fraction > 0.0) || !(options.robust_threshold > 0.0) ||
      !(options.holdout_fraction >= 0.0 && options.holdout_fraction < 1.0) || !(options.marker_noise >= 0.0) ||
      options.modes < 1)
    throw Error("identify: an option is out of range (identifiable fraction and robust threshold > 0, holdout in "
                "[0, 1), marker noise >= 0, modes >= 1)");
  if (record.force && record.force_case.empty())
    throw RecordingError("a force log needs the contact case it presses (--case NAME)");

  // The prior, with the caller's fixed values in it.
  Material prior = robot.material;
  std::array<bool, kParameters> fixed{};
  Theta theta = identify_detail::theta_of(prior);
  for (const auto& [name, value] : options.fixed) {
    const int i = parameter_index(name);
    check_value(i, name, value);
    fixed[static_cast<std::size_t>(i)] = true;
    theta[i] = identify_detail::logarithmic(i) ? std::log(value) : value;
  }
  prior = identify_detail::material_of(theta, prior);
  const Theta theta_prior = theta;

  // Each marker of the record at its site (in the record's order), bound to its element.
  const MarkerRecord& markers = record.markers;
  const int m = static_cast<int>(markers.markers.size());
  std::vector<MarkerSite> sites;
  for (const std::string& name : markers.markers) {
    const auto it = std::find_if(record.sites.begin(), record.sites.end(), [&](const MarkerSite& s) { return s.name == name; });
    if (it == record.sites.end()) throw RecordingError("marker '" + name + "' of the marker record has no site");
    sites.push_back(*it);
  }
  const SparseMatrix T = marker_operator(model, sites, kMaxSiteDistance);

  const identify_detail::InputSamples inputs = identify_detail::input_samples(record, model.p());
  const double t_last = inputs.t0 + inputs.dt * static_cast<double>(inputs.u.cols() - 1);
  for (std::size_t f = 0; f < markers.frames(); ++f)
    if (markers.t[f] < inputs.t0 - 0.5 * inputs.dt || markers.t[f] > t_last + 0.5 * inputs.dt)
      throw RecordingError("marker frame " + std::to_string(f) + " at t = " + std::to_string(markers.t[f]) +
                           " s lies outside the inputs log (" + std::to_string(inputs.t0) + " to " +
                           std::to_string(t_last) + " s): both must be on one clock and the log must cover the markers");
  const SparseMatrix B = input_matrix(model, record);
  const Eigen::Vector3d gravity = robot.gravity.value_or(Eigen::Vector3d::Zero());
  const MaterialBasis basis = material_basis(model);

  // Observations: every seen marker of every frame; the last holdout_fraction of the frames held out.
  const std::size_t frames = markers.frames();
  const std::size_t fitted = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil((1.0 - options.holdout_fraction) * static_cast<double>(frames))));
  std::vector<identify_detail::Observation> fit_obs, holdout_obs;
  for (std::size_t f = 0; f < frames; ++f)
    for (int j = 0; j < m; ++j) {
      const Eigen::Vector3d c = markers.positions.block<3, 1>(3 * j, static_cast<Eigen::Index>(f));
      if (!c.allFinite()) continue;
      (f < fitted ? fit_obs : holdout_obs).push_back({j, static_cast<int>(f), c, sites[static_cast<std::size_t>(j)].at});
    }

  IdentificationResult result;
  result.parameters.resize(kParameters);
  for (int i = 0; i < kParameters; ++i) {
    IdentifiedParameter& p = result.parameters[static_cast<std::size_t>(i)];
    p.name = identified_parameter_names()[static_cast<std::size_t>(i)];
    p.prior = identify_detail::logarithmic(i) ? std::exp(theta_prior[i]) : theta_prior[i];
    p.fixed = fixed[static_cast<std::size_t>(i)];
    p.ci95_lo = p.ci95_hi = p.relative_std = kNaN;
  }

  const bool run_static = options.stage != IdentifyStage::dynamic_only;
  const bool run_dynamic = options.stage != IdentifyStage::static_only;
  std::unique_ptr<identify_detail::MarkerModel> marker_model =
      run_static ? identify_detail::quasi_static_model(basis, B, gravity, T, inputs, markers.t)
                 : identify_detail::modal_model(basis, B, gravity, T, inputs, markers.t, options.modes);

  // The camera-to-model map on the rest frame, against the sites where the model puts them at rest:
  // under gravity the rest shape is not the mesh's, and its sag scales as rho / E, which the prior
  // may have wrong by a factor; the scale of the prior's rest displacement that registers best wins.
  // The rest frame is the record's (the prior's displacement there, its inputs included), or the
  // mean of a separate rest record (the prior's displacement under gravity alone).
  Eigen::MatrixXd D;
  marker_model->predict(theta, D);
  RegistrationOptions registration = options.registration;
  MarkerRecord rest_record;
  Eigen::VectorXd rest_displacement = Eigen::VectorXd::Zero(3 * m);
  if (record.rest) {
    rest_record = rest_frame(*record.rest, markers.markers, "the rest record");
    registration.frame = 0;
    if (gravity.squaredNorm() > 0.0) {
      identify_detail::InputSamples none = inputs;
      none.u.setZero();
      Eigen::MatrixXd G;
      identify_detail::quasi_static_model(basis, B, gravity, T, none, {none.t0})->predict(theta, G);
      rest_displacement = G.col(0);
    }
  } else if (static_cast<Eigen::Index>(registration.frame) < D.cols()) {
    rest_displacement = D.col(static_cast<Eigen::Index>(registration.frame));
  }
  const MarkerRecord& rest = record.rest ? rest_record : markers;
  std::optional<Registration> best;
  std::string first_error;
  for (const double scale : {1.0, 0.0, 0.5, 2.0, 0.25, 4.0}) {
    std::vector<MarkerSite> rest_sites = sites;
    for (int j = 0; j < m; ++j) rest_sites[static_cast<std::size_t>(j)].at += scale * rest_displacement.segment<3>(3 * j);
    try {
      Registration r = register_markers(rest, rest_sites, registration);
      if (!best || r.rms < best->rms) best = std::move(r);
    } catch (const RecordingError& e) {
      if (first_error.empty()) first_error = e.what();
    }
    if (rest_displacement.squaredNorm() == 0.0) break;  // nothing to scale
  }
  if (!best) throw RecordingError(first_error);
  result.registration = *best;
  result.registration_rms_m = result.registration.rms;
  RigidTransform pose = result.registration.camera_to_model;
  // A first guess of the noise: the registration's RMS is of 3D distances, a coordinate's share of
  // it 1 / sqrt(3); each fit re-estimates it from its inlier residuals.
  double sigma = options.marker_noise > 0.0 ? options.marker_noise
                                            : std::max(result.registration.rms * std::sqrt(1.0 / 3.0), 1e-6);
  std::vector<double> weights(static_cast<std::size_t>(m), 1.0);

  // One stage: fit the wanted parameters; while one is not identifiable, hold the least informed one
  // at its value when the stage began (the prior, or an earlier stage's estimate, which then stands)
  // and fit again (another may become identifiable once a confounded one is held).
  const auto run_stage = [&](identify_detail::MarkerModel& model_of_stage, std::array<bool, kParameters> wanted,
                             const std::string& stage) {
    const Theta start = theta;
    std::optional<ModalDamping> first_mode;
    for (int i = 0; i < kParameters; ++i) wanted[static_cast<std::size_t>(i)] = wanted[static_cast<std::size_t>(i)] && !fixed[static_cast<std::size_t>(i)];
    for (int round = 0; round <= kParameters; ++round) {
      // A start 30-60 % wrong in E and rho may put the model's time scale outside the basin of the
      // true minimum: each fit starts from the best time scale of a scan instead (time_scale_start();
      // again after a parameter is held, which moves the others).
      if (wanted[0] && wanted[2])
        theta = identify_detail::time_scale_start(model_of_stage, fit_obs, theta, pose, sigma, options.robust_threshold,
                                                  kTimeScaleSpan, kTimeScaleStep);
      identify_detail::FitSettings settings;
      settings.free = wanted;
      settings.sigma = sigma;
      settings.robust_threshold = options.robust_threshold;
      settings.max_iterations = options.max_iterations;
      // nu held because no record informed it is not known: the others' intervals allow for it
      // anywhere in the robot file's range (a uniform distribution's standard deviation).
      if (!wanted[1] && !fixed[1] && !result.parameters[1].identifiable)
        settings.held_std[1] = (limits::poisson_max - limits::poisson_min) / std::sqrt(12.0);
      const identify_detail::FitResult fit = identify_detail::fit_markers(model_of_stage, fit_obs, m, theta, pose, settings);
      result.iterations += fit.iterations;
      theta = fit.theta;
      pose = fit.pose;
      weights = fit.marker_weight;
      Eigen::Matrix<double, kParameters, kParameters> cov = fit.theta_covariance, cov_marginal = fit.theta_covariance_marginal;
      if (options.marker_noise <= 0.0) {
        cov *= (fit.sigma_estimate * fit.sigma_estimate) / (sigma * sigma);
        cov_marginal *= (fit.sigma_estimate * fit.sigma_estimate) / (sigma * sigma);
        sigma = fit.sigma_estimate;
      }
      int worst = -1;
      double worst_std = options.identifiable_fraction;
      for (int i = 0; i < kParameters; ++i) {
        if (!wanted[static_cast<std::size_t>(i)]) continue;
        const double r = relative_std(theta, theta_prior, cov, i);
        if (!(r <= worst_std)) {
          worst = i;
          worst_std = std::isnan(r) ? std::numeric_limits<double>::infinity() : r;
        }
      }
      if (worst < 0) {
        for (int i = 0; i < kParameters; ++i) {
          if (!wanted[static_cast<std::size_t>(i)]) continue;
          IdentifiedParameter& p = result.parameters[static_cast<std::size_t>(i)];
          p.identifiable = true;
          p.stage = stage;
          p.relative_std = relative_std(theta, theta_prior, cov, i);
          std::tie(p.ci95_lo, p.ci95_hi) = interval95(theta, cov_marginal, i);
        }
        // A parameter held because the record does not inform it is not known: the intervals also
        // span the fits with it at either end of the range it may lie in, each with its conditional
        // interval. For nu, the robot file's range: the others' dependence on it is not linear (the
        // stiffness of a clamped body grows without bound as nu nears 0.5), so the marginal
        // interval about the held value may not reach as far. For a Rayleigh coefficient, the
        // range the first mode's damping ratio leaves it (held_damping_max()): the record may
        // inform it a little, but holding it away from that biases the other coefficient.
        std::vector<std::pair<int, double>> ends;
        if (settings.held_std[1] > 0.0) ends = {{1, limits::poisson_min}, {1, limits::poisson_max}};
        for (const int h : {3, 4})
          if (first_mode && !wanted[static_cast<std::size_t>(h)] && wanted[static_cast<std::size_t>(7 - h)] &&
              !fixed[static_cast<std::size_t>(h)] && !result.parameters[static_cast<std::size_t>(h)].identifiable) {
            ends.emplace_back(h, 0.0);
            ends.emplace_back(h, held_damping_max(h, *first_mode));
          }
        for (const auto& [h, end] : ends) {
          Theta t = theta;
          t[h] = end;
          identify_detail::FitSettings at_end = settings;
          at_end.held_std = {};
          const identify_detail::FitResult f = identify_detail::fit_markers(model_of_stage, fit_obs, m, t, pose, at_end);
          result.iterations += f.iterations;
          const double scale = options.marker_noise > 0.0 ? 1.0 : (f.sigma_estimate * f.sigma_estimate) / (sigma * sigma);
          for (int i = 0; i < kParameters; ++i) {
            if (!wanted[static_cast<std::size_t>(i)]) continue;
            IdentifiedParameter& p = result.parameters[static_cast<std::size_t>(i)];
            const auto [lo, hi] = interval95(f.theta, scale * f.theta_covariance, i);
            p.ci95_lo = std::min(p.ci95_lo, lo);
            p.ci95_hi = std::max(p.ci95_hi, hi);
          }
        }
        return;
      }
      IdentifiedParameter& p = result.parameters[static_cast<std::size_t>(worst)];
      if (!p.identifiable) {  // else an earlier stage's estimate stands, with its interval
        p.stage = stage;
        p.relative_std = worst_std;
        p.ci95_lo = p.ci95_hi = kNaN;
      }
      // The first mode's damping as the fit with both Rayleigh coefficients free found it: what
      // bounds the one held now (held_damping_max()).
      if ((worst == 3 || worst == 4) && wanted[3] && wanted[4])
        first_mode = modal_damping_of(basis, identify_detail::material_of(theta, prior), 1).front();
      wanted[static_cast<std::size_t>(worst)] = false;
      theta[worst] = start[worst];
    }
  };

  if (run_static) {
    // rho enters a static record only through gravity (MATH.md §10 notes).
    run_stage(*marker_model, {true, true, gravity.squaredNorm() > 0.0, false, false}, "static");
  }
  if (run_dynamic) {
    if (run_static)
      marker_model = identify_detail::modal_model(basis, B, gravity, T, inputs, markers.t, options.modes);
    run_stage(*marker_model, {true, true, true, true, true}, "dynamic");
  }

  // Final values, errors per frame, held-out frames.
  for (int i = 0; i < kParameters; ++i)
    result.parameters[static_cast<std::size_t>(i)].value = identify_detail::logarithmic(i) ? std::exp(theta[i]) : theta[i];
  result.material = identify_detail::material_of(theta, prior);
  result.modal_damping = modal_damping_of(basis, result.material, 4);
  result.camera_to_model = pose;
  result.marker_noise_m = sigma;
  for (int j = 0; j < m; ++j)
    if (weights[static_cast<std::size_t>(j)] < 0.5) result.outlier_markers.push_back(markers.markers[static_cast<std::size_t>(j)]);
  marker_model->predict(theta, D);
  std::vector<double> ss(frames, 0.0), count(frames, 0.0);
  double fit_ss = 0.0, fit_n = 0.0, hold_ss = 0.0, hold_n = 0.0;
  for (const auto* obs : {&fit_obs, &holdout_obs})
    for (const identify_detail::Observation& o : *obs) {
      if (weights[static_cast<std::size_t>(o.marker)] < 0.5) continue;
      const double e2 = (pose.apply(o.camera) - o.site - D.block<3, 1>(3 * o.marker, o.frame)).squaredNorm();
      ss[static_cast<std::size_t>(o.frame)] += e2;
      count[static_cast<std::size_t>(o.frame)] += 1.0;
      (obs == &fit_obs ? fit_ss : hold_ss) += e2;
      (obs == &fit_obs ? fit_n : hold_n) += 1.0;
    }
  result.marker_rms_m = fit_n > 0 ? std::sqrt(fit_ss / fit_n) : kNaN;
  result.holdout_marker_rms_m = hold_n > 0 ? std::sqrt(hold_ss / hold_n) : kNaN;
  for (std::size_t f = 0; f < frames; ++f) {
    result.frame_t.push_back(markers.t[f]);
    result.frame_rms_m.push_back(count[f] > 0 ? std::sqrt(ss[f] / count[f]) : kNaN);
    result.frame_fitted.push_back(f < fitted);
  }
  result.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

nlohmann::json identification_report(const IdentificationResult& r) {
  const auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json parameters = nlohmann::json::object();
  for (const IdentifiedParameter& p : r.parameters)
    parameters[p.name] = {{"value", p.value},
                          {"prior", p.prior},
                          {"ci95", std::isfinite(p.ci95_lo) ? nlohmann::json::array({p.ci95_lo, p.ci95_hi}) : nlohmann::json(nullptr)},
                          {"relative_std", number(p.relative_std)},
                          {"identifiable", p.identifiable},
                          {"fixed", p.fixed},
                          {"stage", p.stage.empty() ? nlohmann::json(nullptr) : nlohmann::json(p.stage)}};
  nlohmann::json damping = nlohmann::json::array();
  for (const ModalDamping& d : r.modal_damping)
    damping.push_back({{"frequency_hz", d.frequency_hz}, {"damping_ratio", d.damping_ratio}});
  nlohmann::json residual = nlohmann::json::array();
  for (std::size_t j = 0; j < r.registration.residual.size(); ++j) residual.push_back(number(r.registration.residual[j]));
  return {{"parameters", parameters},
          {"marker_rms_m", number(r.marker_rms_m)},
          {"holdout_marker_rms_m", number(r.holdout_marker_rms_m)},
          {"registration_rms_m", r.registration_rms_m},
          {"registration_residual_m", residual},
          {"marker_noise_m", r.marker_noise_m},
          {"outlier_markers", r.outlier_markers},
          {"modal_damping", damping},
          {"camera_to_model", to_json(r.camera_to_model)},
          {"iterations", r.iterations},
          {"time_s", r.time_s}};
}

void write_identified_robot(const std::filesystem::path& robot_file, const Material& material,
                            const std::filesystem::path& out) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(robot_file.string());
  } catch (const YAML::Exception& e) {
    throw Error(robot_file.string() + ": cannot be read again to write the identified robot (" + e.what() + ")");
  }
  YAML::Node mat;
  mat["youngs_modulus"] = material.youngs_modulus;
  mat["poisson_ratio"] = material.poisson_ratio;
  mat["density"] = material.density;
  mat["rayleigh"]["mass"] = material.rayleigh_mass;
  mat["rayleigh"]["stiffness"] = material.rayleigh_stiffness;
  root["material"] = mat;
  // A mesh or STL beside the robot file: its path made absolute, so the copy finds it.
  if (root["geometry"] && root["geometry"]["path"]) {
    const std::filesystem::path p = root["geometry"]["path"].as<std::string>();
    if (p.is_relative()) root["geometry"]["path"] = std::filesystem::absolute(robot_file.parent_path() / p).lexically_normal().string();
  }
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << root;
  std::ofstream f(out);
  f << "# " << robot_file.filename().string() << " with the material identified by `proprio identify` (docs/identify.md)\n"
    << e.c_str() << "\n";
  if (!f) throw Error(out.string() + ": cannot be written");
}

}  // namespace proprio::codegen
