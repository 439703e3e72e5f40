// generate(): the numbers behind the generated headers (MATH.md §3–§8). Choices (output nodes,
// default noise, default lambda) are documented in emit.hpp and docs/codegen.md.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>

#include "linalg/dense_algebra.hpp"
#include "proprio/codegen/emit.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/sparse_cholesky.hpp"
#include "proprio/strategies/steady_state_kalman.hpp"

namespace proprio::codegen {
namespace {

void report(const GenerateOptions& o, std::string_view stage, double fraction) {
  if (o.progress) o.progress(stage, fraction);
}

std::string read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw GenerateError("cannot read robot file '" + file.string() + "'");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string hex64(std::uint64_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, v >>= 4) s[static_cast<std::size_t>(i)] = digits[v & 0xf];
  return s;
}

std::string hash_text(std::string_view bytes) { return "fnv1a64:" + hex64(fnv1a64(bytes)); }

void require_finite(const Eigen::MatrixXd& m, const std::string& what) {
  if (!m.allFinite()) throw GenerateError(what + " has non-finite entries; nothing was generated");
}

// Output nodes: each IMU's plate nodes (i, j, k), then per contact case the free node nearest
// the centroid of its group's nodes ("<case>.centre"; ties to the lower index).
std::vector<OutputNode> choose_outputs(const FemModel& model, const std::vector<ImuPlate>& plates) {
  const auto& X = model.mesh.nodes;
  std::vector<OutputNode> out;
  const char* tag[3] = {".i", ".j", ".k"};
  for (const auto& p : plates)
    for (int a = 0; a < 3; ++a) out.push_back({p.name + tag[a], p.nodes[static_cast<std::size_t>(a)], X.col(p.nodes[static_cast<std::size_t>(a)])});
  for (const auto& g : model.contacts) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int n : g.nodes) c += X.col(n);
    c /= static_cast<double>(std::max<std::size_t>(g.nodes.size(), 1));
    int best = -1;
    double bd = 0.0;
    for (int n = 0; n < model.mesh.node_count(); ++n) {
      if (model.free_of_global[static_cast<std::size_t>(3 * n)] < 0) continue;
      const double d = (X.col(n) - c).squaredNorm();
      if (best < 0 || d < bd) best = n, bd = d;
    }
    if (best < 0) throw GenerateError("contact case '" + g.name + "': the model has no free node");
    out.push_back({g.name + ".centre", best, X.col(best)});
  }
  return out;
}

// Rows 3 o + c of the output: free dof of (node, c), zero row when clamped.
Eigen::MatrixXd output_rows(const FemModel& model, const std::vector<OutputNode>& outputs, const Eigen::MatrixXd& V) {
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(3 * static_cast<Eigen::Index>(outputs.size()), V.cols());
  for (std::size_t o = 0; o < outputs.size(); ++o)
    for (int c = 0; c < 3; ++c) {
      const int f = model.free_of_global[static_cast<std::size_t>(3 * outputs[o].node + c)];
      if (f >= 0) R.row(static_cast<Eigen::Index>(3 * o) + c) = V.row(f);
    }
  return R;
}

// Default noise, lambda, static gain and steady-state Kalman gain of one case (docs/codegen.md).
void estimator_defaults(const GeneratedRobot& g, const FemModel& model, const GenerateOptions& o, GeneratedCase& c) {
  const ReducedModel& m = c.model;
  const Eigen::Index r = m.r, q = m.force_inputs;
  const DefaultNoise& dn = o.noise;
  // Force scale f0_k: moves the farthest-moving node by force_scale_fraction * L.
  c.force_scale = static_force_scales(model, c.Phi, dn.force_scale_fraction * g.length, "contact case '" + m.name + "'");
  const dense_algebra::Cholesky kr(m.Kr);
  if (!kr.ok()) throw GenerateError("contact case '" + m.name + "': Kr is not positive definite");
  const Eigen::MatrixXd S = kr.solve(m.Br_f) * c.force_scale.asDiagonal();  // static responses, r x q
  Eigen::VectorXd s = S.cwiseAbs().rowwise().maxCoeff();
  s = s.cwiseMax(1e-12 * s.maxCoeff());
  const Eigen::VectorXd ev = dense_algebra::generalized_symmetric_eigen(m.Kr, m.Mr, false).values;
  const double omega1 = std::sqrt(std::max(ev(0), 0.0));
  c.lowest_frequency_hz = omega1 / (2.0 * M_PI);
  c.Qz_diagonal.resize(2 * r);
  c.Qz_diagonal.head(r) = (dn.process_fraction * omega1 * s).array().square();
  c.Qz_diagonal.tail(r) = (dn.process_fraction * s).array().square();
  c.Cf_diagonal = (dn.force_walk_fraction * c.force_scale).array().square();
  // R: per IMU, sigma_theta * plate size on displacements, sigma_omega * plate size on rates;
  // rows as in include/proprio/sensors.hpp: [velocities of all IMUs; displacements of all IMUs].
  const Eigen::Index m6 = c.HU1.rows();
  const Eigen::VectorXd rd = plate_noise_variances(g.plates, dn.orientation_std_rad);
  const Eigen::VectorXd rv = plate_noise_variances(g.plates, dn.rate_std_rad_s);
  c.R_diagonal.resize(g.rates ? 2 * m6 : m6);
  if (g.rates) c.R_diagonal << rv, rd;
  else c.R_diagonal = rd;
  // lambda of (3.4): Gaussian prior xi ~ N(0, (E_0 / r) Kr^-1), E_0 = mean_k xi_k^T Kr xi_k.
  if (o.lambda) {
    if (!(*o.lambda >= 0.0) || !std::isfinite(*o.lambda)) throw GenerateError("lambda must be finite and >= 0");
    c.lambda = *o.lambda;
  } else {
    const double E0 = (S.transpose() * m.Kr * S).diagonal().mean();
    c.lambda = static_cast<double>(r) / E0;
  }
  // Static gain (3.4): (U_1^T H^T R^-1 H U_1 + lambda Kr)^-1 U_1^T H^T R^-1 on the displacement rows.
  const Eigen::MatrixXd RiH = rd.cwiseInverse().asDiagonal() * c.HU1;
  const dense_algebra::Cholesky normal(c.HU1.transpose() * RiH + c.lambda * m.Kr);
  if (!normal.ok())
    throw GenerateError("contact case '" + m.name + "': the static least-squares normal matrix is singular (H U_1 rank " +
                        std::to_string(c.observability.hu1_rank) + " of r = " + std::to_string(r) + " with lambda = 0)");
  c.static_gain = normal.solve(RiH.transpose());
  // Steady-state Kalman gain (MATH.md §4) from the online DARE solver.
  const Eigen::Index z = 2 * r, x = z + q;
  Eigen::MatrixXd F = Eigen::MatrixXd::Identity(x, x);
  F.topLeftCorner(z, z) = c.discrete.A1;
  F.topRightCorner(z, q) = c.discrete.Af;
  Eigen::MatrixXd Hx = Eigen::MatrixXd::Zero(c.R_diagonal.size(), x);
  if (g.rates) {
    Hx.block(0, 0, m6, r) = c.HU1;
    Hx.block(m6, r, m6, r) = c.HU1;
  } else {
    Hx.block(0, r, m6, r) = c.HU1;
  }
  Eigen::MatrixXd Qw = Eigen::MatrixXd::Zero(x, x);
  Qw.diagonal() << c.Qz_diagonal, c.Cf_diagonal;
  const Eigen::MatrixXd R = c.R_diagonal.asDiagonal();
  const DareSolution dare = solve_filter_dare(F, Hx, Qw, R);
  c.dare_residual = dare.residual;
  if (dare.status == Status::ok) c.steady_state_gain = dare.K;
}

}  // namespace

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char b : bytes) {
    h ^= b;
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string source_hash(const std::filesystem::path& robot_file) { return hash_text(read_bytes(robot_file)); }

// Documented in emit.hpp (docs/codegen.md, "Model error").
std::vector<Eigen::MatrixXd> model_error_covariances(const FemModel& model, const SparseMatrix& H,
                                                     const std::vector<GeneratedCase>& cases,
                                                     const std::vector<ImuPlate>& plates, double gyro_bias, bool rates,
                                                     double horizon_s) {
  const Eigen::Index n = model.n(), m6 = 6 * static_cast<Eigen::Index>(plates.size()), ny = rates ? 2 * m6 : m6;
  if (H.rows() != m6 || H.cols() != n) throw GenerateError("model error: H must be 6m x n");
  if (!(gyro_bias >= 0.0) || !(horizon_s > 0.0) || !std::isfinite(horizon_s))
    throw GenerateError("model error: the gyro bias must be >= 0 and the horizon > 0");
  // Every case's force columns A_e B side by side: one PMI run of the full model (MATH.md §2).
  std::vector<Eigen::Index> first;
  Eigen::Index cols = 0;
  for (const auto& c : cases) first.push_back(cols), cols += c.model.force_inputs;
  Eigen::MatrixXd U(n, cols);
  double dt = 0.0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const GeneratedCase& c = cases[i];
    const int ci = model.contact_index(c.model.name);
    U.middleCols(first[i], c.model.force_inputs) = Eigen::MatrixXd(model.contacts[static_cast<std::size_t>(ci)].A_e) * c.force_basis;
    if (c.HU1.rows() != m6 || c.static_response.rows() != m6 || c.Cf_diagonal.size() != c.model.force_inputs)
      throw GenerateError("model error: case '" + c.model.name + "' has inconsistent sizes");
    dt = c.model.dt;
  }
  std::vector<Eigen::MatrixXd> out(cases.size(), Eigen::MatrixXd::Zero(ny, ny));
  if (cols > 0 && dt > 0.0) {
    const SparseMatrix C = model.C();
    const SparseMatrix M1 = model.M / dt + 0.5 * C + (0.25 * dt) * model.K;
    const SparseMatrix M2 = -model.M / dt + 0.5 * C + (0.25 * dt) * model.K;
    const SparseCholesky M1f(M1, "M1 = M/T + C/2 + K T/4", "is the model clamped?", SparseCholesky::Form::supernodal);
    Eigen::MatrixXd X = Eigen::MatrixXd::Zero(n, cols), V = X, Vn(n, cols);
    std::vector<Eigen::MatrixXd> Zc, D;  // each case's reduced state [xi'; xi] per force column, its D
    for (const auto& c : cases) {
      Zc.push_back(Eigen::MatrixXd::Zero(2 * c.model.r, c.model.force_inputs));
      D.push_back(c.static_response - c.HU1 * dense_algebra::Cholesky(c.model.Kr).solve(c.model.Br_f));
    }
    const long steps = std::max(1L, std::lround(horizon_s / dt));
    Eigen::MatrixXd E(ny, 0);
    for (long k = 0; k < steps; ++k) {
      Vn = M1f.solve(U - M2 * V - model.K * X);
      X += (0.5 * dt) * (V + Vn);
      V = Vn;
      const Eigen::MatrixXd HX = H * X, HV = H * V;
      for (std::size_t i = 0; i < cases.size(); ++i) {
        const GeneratedCase& c = cases[i];
        const Eigen::Index r = c.model.r, q = c.model.force_inputs;
        Zc[i] = c.discrete.A1 * Zc[i] + c.discrete.Af;  // unit step of each force component
        E.resize(ny, q);
        if (rates) E.topRows(m6) = HV.middleCols(first[i], q) - c.HU1 * Zc[i].topRows(r);
        E.bottomRows(m6) = HX.middleCols(first[i], q) - c.HU1 * Zc[i].bottomRows(r) - D[i];
        out[i] += E * c.Cf_diagonal.asDiagonal() * E.transpose();
      }
    }
  }
  if (rates)
    for (std::size_t p = 0; p < plates.size(); ++p) {
      Eigen::Matrix<double, 6, 3> S;
      for (int e = 0; e < 3; ++e) {
        const Eigen::Vector3d axis = Eigen::Vector3d::Unit(e);
        S.col(e) << axis.cross(plates[p].p_ij), axis.cross(plates[p].p_jk);
      }
      const Eigen::Index o = 6 * static_cast<Eigen::Index>(p);
      for (auto& R : out) R.block<6, 6>(o, o) += (gyro_bias * gyro_bias) * S * S.transpose();
    }
  for (auto& R : out) R = (0.5 * (R + R.transpose())).eval();
  return out;
}

// Documented in emit.hpp (MATH.md §7).
void restrict_to_observable_forces(GeneratedCase& c, bool rates) {
  const Eigen::Index qc = c.model.force_inputs;
  const Eigen::MatrixXd& basis = c.observability.observable_force_basis;
  c.removed_force_directions = c.observability.unobservable_force_directions;
  if (basis.cols() == qc) {
    c.force_basis = Eigen::MatrixXd::Identity(qc, qc);
    return;
  }
  if (basis.cols() == 0)
    throw GenerateError("contact case '" + c.model.name +
                        "': no contact-force direction reaches the reduced motion (Af = 0, MATH.md §7); "
                        "the contact group lies where the retained modes do not move");
  c.force_basis = basis;
  c.model.Br_f = c.model.Br_f * basis;
  c.discrete.Af = c.discrete.Af * basis;
  c.model.force_inputs = static_cast<int>(basis.cols());
  c.observability = analyze_observability(c.HU1, c.discrete.A1, c.discrete.Af, rates);
  c.observability.unobservable_force_directions = c.removed_force_directions;
}

GeneratedRobot generate(const std::filesystem::path& robot_file, const GenerateOptions& options) {
  const std::string bytes = read_bytes(robot_file);
  RobotSpec robot;
  const FemModel model =
      load_model(robot_file, &robot, [&](const std::string& stage) { report(options, stage, 0.0); }, options.mesh);
  GeneratedRobot g = generate(robot, model, bytes, options);
  g.source_name = robot_file.filename().string();
  return g;
}

GeneratedRobot generate(const RobotSpec& robot, const FemModel& model, std::string_view source_bytes,
                        const GenerateOptions& options) {
  std::vector<std::string> case_names;
  for (const ContactSpec& c : robot.contacts) case_names.push_back(c.name);
  check_generated_names(robot.name, case_names);
  GeneratedRobot g;
  g.robot = robot;
  g.source_name = robot.source.empty() ? robot.name + ".yaml" : robot.source.filename().string();
  g.source_hash = hash_text(source_bytes);
  g.n = model.n();
  g.noise = options.noise;
  g.nodes = model.mesh.nodes;
  g.global_of_free = model.global_of_free;
  g.length = robot_length(model);
  if (robot.sensors.imus.empty() && !robot.sensors.place)
    throw GenerateError("robot '" + robot.name + "' has no IMUs: give sensors.imus or sensors.place (docs/robot-file.md)");

  // 1. Reduction of every contact case (MATH.md §3).
  RobotReductionOptions ro = options.reduction ? *options.reduction : robot_reduction_options(robot);
  ro.compute_errors = options.compute_errors;
  if (options.route) ro.reduction.route = *options.route;
  if (options.ritz_tolerance) ro.reduction.ritz_tolerance = *options.ritz_tolerance;
  if (ro.robot.empty()) ro.robot = robot.name;
  const ReductionResult reduced = reduce_robot(model, ro, [&](std::string_view stage, double f) { report(options, stage, f); });
  std::vector<ReducedDiscreteModel> discrete;
  for (const auto& m : reduced.models) discrete.push_back(discretize(m));

  // 2. IMU plates: fixed sites, or placement over all cases (MATH.md §7).
  if (robot.sensors.place) {
    report(options, "placing " + std::to_string(*robot.sensors.place) + " IMUs", 0.0);
    std::vector<PlacementCase> pc;
    for (std::size_t i = 0; i < reduced.models.size(); ++i) pc.push_back({reduced.models[i].U1, discrete[i].A1, {}});
    const Placement placement = place_imus(model, pc, *robot.sensors.place, surface_candidates(model), g.rates);
    g.plates = placement.plates;
    g.placed = true;
    g.placement_sigma_min = placement.sigma_min;
  } else {
    for (const auto& imu : robot.sensors.imus) g.plates.push_back(make_plate(model, imu.name, imu.at));
  }
  if (g.plates.size() > 32) throw GenerateError("at most 32 IMUs per sensor set (the online IMU mask is 32 bits)");
  const SparseMatrix H = imu_measurement_matrix(model, g.plates);
  g.outputs = choose_outputs(model, g.plates);

  // 3. K^-1 A_e for every case with the robot's factor of K, the reduction's (MATH.md §5, eq. 3.5).
  const std::shared_ptr<const SparseCholesky> Kf = model.K_factor();

  // 4. Per case.
  std::string unobservable;
  for (std::size_t i = 0; i < reduced.models.size(); ++i) {
    report(options, "case " + reduced.models[i].name, static_cast<double>(i) / static_cast<double>(reduced.models.size()));
    GeneratedCase c;
    c.model = reduced.models[i];
    c.discrete = discrete[i];
    c.HU1 = H * c.model.U1;
    c.HU2 = H * c.model.U2;
    c.observability = analyze_observability(c.HU1, c.discrete.A1, c.discrete.Af, g.rates);
    restrict_to_observable_forces(c, g.rates);
    if (!c.observability.observable() && unobservable.empty())
      unobservable = "contact case '" + c.model.name + "': " + c.observability.describe();
    const int ci = model.contact_index(c.model.name);
    const Eigen::MatrixXd Ae = Eigen::MatrixXd(model.contacts[static_cast<std::size_t>(ci)].A_e) * c.force_basis;
    c.Phi = Kf->solve(Ae);
    // (3.5): f^ = (Phi^T Phi)^-1 Phi^T U_1 xi^, as a least-squares solve (QR) for stability.
    c.projection_gain = dense_algebra::least_squares_solve(c.Phi, c.model.U1);
    c.U1_out = output_rows(model, g.outputs, c.model.U1);
    c.Phi_out = output_rows(model, g.outputs, c.Phi);
    c.static_response = H * c.Phi;
    estimator_defaults(g, model, options, c);
    if (!reduced.cases.empty() && i < reduced.cases.size()) c.errors = reduced.cases[i].errors;
    for (const auto* mm : {&c.discrete.A1, &c.discrete.Af, &c.discrete.Ap, &c.HU1, &c.static_response, &c.projection_gain, &c.static_gain})
      require_finite(*mm, "case '" + c.model.name + "'");
    g.cases.push_back(std::move(c));
  }
  // The measurement rows' model error of every case (one full-order run for all of them).
  report(options, "model error", 0.0);
  const std::vector<Eigen::MatrixXd> model_error =
      model_error_covariances(model, H, g.cases, g.plates, options.noise.gyro_bias_rad_s, g.rates);
  for (std::size_t i = 0; i < g.cases.size(); ++i) g.cases[i].model_error_R = model_error[i];
  // Which cases the sensor set tells apart (MATH.md §11), at the default noise's displacement rows.
  std::vector<Eigen::MatrixXd> responses;
  for (const auto& c : g.cases) responses.push_back(c.static_response * c.force_scale.minCoeff());
  g.separations = case_separations(responses, plate_noise_variances(g.plates, g.noise.orientation_std_rad).asDiagonal().toDenseMatrix());
  if (!unobservable.empty() && !options.allow_unobservable) {
    std::ostringstream s;
    s << "unobservable sensor configuration (MATH.md §7): " << unobservable << ". Robot '" << robot.name << "' has "
      << g.plates.size() << " IMU(s); each IMU measures a rigid plate rotation, at most 3 independent displacements, so r = "
      << g.cases.front().model.r << " needs at least " << (g.cases.front().model.r + 2) / 3
      << " IMUs. Add IMUs (sensors.imus or sensors.place), lower reduction.max_order, or pass --allow-unobservable to "
         "emit sensor sets marked `observable = false` (the estimator then refuses them at compile time).";
    throw GenerateError(s.str());
  }

  // 5. Transfer matrices T_ji = (U_j^T M U_j)^-1 U_j^T M U_i (MATH.md §8).
  report(options, "transfer matrices", 0.0);
  const std::size_t N = g.cases.size();
  std::vector<Eigen::MatrixXd> MU(N);
  for (std::size_t i = 0; i < N; ++i) MU[i] = model.M * g.cases[i].model.U1;
  g.transfer.assign(N, std::vector<Eigen::MatrixXd>(N));
  for (std::size_t j = 0; j < N; ++j) {
    const dense_algebra::Cholesky mr(g.cases[j].model.Mr);
    if (!mr.ok()) throw GenerateError("case '" + g.cases[j].model.name + "': Mr is not positive definite");
    for (std::size_t i = 0; i < N; ++i)
      g.transfer[j][i] = (i == j) ? Eigen::MatrixXd::Identity(g.cases[j].model.r, g.cases[j].model.r)
                                  : Eigen::MatrixXd(mr.solve(g.cases[j].model.U1.transpose() * MU[i]));
  }
  report(options, "", 1.0);
  return g;
}

}  // namespace proprio::codegen
