// Code generation (issue 5): the numbers generate() computes and the text emit_headers() writes.
#include "proprio/codegen/emit.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SparseCholesky>
#include <cmath>
#include <random>
#include <sstream>

#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/simulate.hpp"
#include "proprio/strategies/steady_state_kalman.hpp"

namespace {

using namespace proprio::codegen;

// A coarse clamped cantilever with two contact cases and two IMUs (rank 3 each: r = 6 is
// observable with both, not with one).
std::string robot_yaml(const std::string& imus, const std::string& contacts = "") {
  return R"(name: emit_bar
geometry: {kind: box, size: [0.01, 0.01, 0.08]}
mesh: {element: tet4, size: 0.004}
material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000, rayleigh: {mass: 2.0, stiffness: 0.001}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
contacts: )" + (contacts.empty() ? std::string("[{name: mid, region: {band: {axis: z, from: 0.035, to: 0.045}}}, {name: tip, region: {plane: {point: [0, 0, 0.08], normal: [0, 0, 1]}}}]")
                                 : contacts) +
         "\nsensors: " + imus + "\nsimulation: {dt: 0.001}\nreduction: {energy: 1.0, max_order: 6}\n";
}
const std::string kTwoImus = "{imus: [{name: a, at: [0.005, 0.01, 0.04]}, {name: b, at: [0.0, 0.005, 0.08]}]}";
const std::string kOneImu = "{imus: [{name: a, at: [0.005, 0.01, 0.08]}]}";

struct Fixture {
  RobotSpec robot;
  FemModel model;
  std::string yaml;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.yaml = robot_yaml(kTwoImus);
    x.robot = parse_robot(x.yaml);
    x.model = assemble(x.robot, make_mesh(x.robot));
    return x;
  }();
  return f;
}

const GeneratedRobot& generated() {
  static const GeneratedRobot g = generate(fixture().robot, fixture().model, fixture().yaml);
  return g;
}

double rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

TEST(Generate, EveryCaseHasConsistentSizes) {
  const GeneratedRobot& g = generated();
  ASSERT_EQ(g.cases.size(), 2u);
  EXPECT_EQ(g.cases[0].model.name, "mid");
  EXPECT_EQ(g.cases[1].model.name, "tip");
  ASSERT_EQ(g.plates.size(), 2u);
  ASSERT_EQ(g.outputs.size(), 2u * 3u + 2u);  // plate nodes, then one centre per case
  for (const auto& c : g.cases) {
    const int r = c.model.r, q = 3;
    EXPECT_EQ(r, 6);
    EXPECT_EQ(c.discrete.A1.rows(), 2 * r);
    EXPECT_EQ(c.HU1.rows(), 12);
    EXPECT_EQ(c.HU1.cols(), r);
    EXPECT_EQ(c.projection_gain.rows(), q);
    EXPECT_EQ(c.projection_gain.cols(), r);
    EXPECT_EQ(c.U1_out.rows(), 3 * 8);
    EXPECT_EQ(c.static_gain.rows(), r);
    EXPECT_EQ(c.static_gain.cols(), 12);
    EXPECT_EQ(c.R_diagonal.size(), 24);
    EXPECT_TRUE(c.observability.observable()) << c.observability.describe();
    ASSERT_EQ(c.steady_state_gain.rows(), 2 * r + q) << "DARE residual " << c.dare_residual;
    EXPECT_EQ(c.steady_state_gain.cols(), 24);
  }
  EXPECT_EQ(g.source_hash.rfind("fnv1a64:", 0), 0u);
}

// The emitted static response at the sensors is the full model's H K^-1 A_e (an independent
// sparse LDL^T solve here), not the reduced H U_1 Kr^-1 Brf: the identification score needs the
// exact one (static_least_squares.hpp), and the two differ once U_1 is truncated.
TEST(Generate, StaticResponseIsTheFullModelsAtTheSensors) {
  const GeneratedRobot& g = generated();
  const FemModel& m = fixture().model;
  const SparseMatrix H = imu_measurement_matrix(m, g.plates);
  const Eigen::SimplicialLDLT<SparseMatrix> K(m.K);
  ASSERT_EQ(K.info(), Eigen::Success);
  for (const auto& c : g.cases) {
    const auto& contact = m.contacts[static_cast<std::size_t>(m.contact_index(c.model.name))];
    const Eigen::MatrixXd x = K.solve(Eigen::MatrixXd(Eigen::MatrixXd(contact.A_e) * c.force_basis));
    const Eigen::MatrixXd full = H * x;
    ASSERT_EQ(c.static_response.rows(), c.HU1.rows());
    ASSERT_EQ(c.static_response.cols(), c.force_basis.cols());
    EXPECT_LT(rel(c.static_response, full), 1e-10) << c.model.name;
    const Eigen::MatrixXd reduced = c.HU1 * Eigen::MatrixXd(c.model.Kr).llt().solve(Eigen::MatrixXd(c.model.Br_f * c.force_basis));
    EXPECT_GT(rel(reduced, full), 1e-6) << c.model.name << ": the reduced response should be truncated";
    EXPECT_LT(rel(reduced, full), 0.5) << c.model.name << ": but close";
  }
}

// H U_1 is the rigid-plate measurement matrix times U_1; output rows are U_1's rows at the nodes.
TEST(Generate, MeasurementBlocksAndOutputRowsComeFromU1) {
  const GeneratedRobot& g = generated();
  const FemModel& m = fixture().model;
  const SparseMatrix H = imu_measurement_matrix(m, g.plates);
  for (const auto& c : g.cases) {
    EXPECT_LT(rel(c.HU1, Eigen::MatrixXd(H * c.model.U1)), 1e-15);
    for (std::size_t o = 0; o < g.outputs.size(); ++o)
      for (int a = 0; a < 3; ++a) {
        const int f = m.free_of_global[3 * g.outputs[o].node + a];
        ASSERT_GE(f, 0);
        EXPECT_EQ(c.U1_out.row(3 * static_cast<int>(o) + a), c.model.U1.row(f));
        EXPECT_EQ(c.Phi_out.row(3 * static_cast<int>(o) + a), c.Phi.row(f));
      }
  }
  EXPECT_EQ(g.outputs[0].name, "a.i");
  EXPECT_EQ(g.outputs[6].name, "mid.centre");
  EXPECT_EQ(g.outputs[7].name, "tip.centre");
  EXPECT_NEAR(g.outputs[7].position.z(), 0.08, 1e-12) << "tip centre must lie on the tip face";
}

// (3.4) against a direct solve: the stacked least-squares problem
// min |R^-1/2 (H U_1 xi - y)|^2 + |sqrt(lambda) L^T xi|^2, Kr = L L^T, by QR.
TEST(Generate, StaticGainReproducesADirectSolve) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  for (const auto& c : generated().cases) {
    const Eigen::Index r = c.model.r, m6 = c.HU1.rows();
    const Eigen::VectorXd rd = c.R_diagonal.tail(m6);  // displacement block (rates first)
    Eigen::VectorXd y(m6);
    for (Eigen::Index i = 0; i < m6; ++i) y(i) = 1e-4 * n01(rng);
    Eigen::MatrixXd A(m6 + r, r);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(m6 + r);
    A.topRows(m6) = rd.cwiseSqrt().cwiseInverse().asDiagonal() * c.HU1;
    b.head(m6) = rd.cwiseSqrt().cwiseInverse().asDiagonal() * y;
    const Eigen::MatrixXd L = c.model.Kr.llt().matrixL();
    A.bottomRows(r) = std::sqrt(c.lambda) * L.transpose();
    const Eigen::VectorXd direct = A.colPivHouseholderQr().solve(b);
    EXPECT_LT(rel(c.static_gain * y, direct), 1e-10) << c.model.name;
    EXPECT_GT(c.lambda, 0.0);
  }
}

// (3.5) against a direct solve with an independent factorization of K (simplicial LDL^T):
// f^ = argmin |Phi f - U_1 xi|.
TEST(Generate, ProjectionGainReproducesADirectSolve) {
  const FemModel& m = fixture().model;
  Eigen::SimplicialLDLT<SparseMatrix> ldlt(m.K);
  ASSERT_EQ(ldlt.info(), Eigen::Success);
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  for (const auto& c : generated().cases) {
    const Eigen::MatrixXd Ae(m.contacts[static_cast<std::size_t>(m.contact_index(c.model.name))].A_e);
    const Eigen::MatrixXd Phi = ldlt.solve(Ae);
    EXPECT_LT(rel(c.Phi, Phi), 1e-9);
    Eigen::VectorXd xi(c.model.r);
    for (Eigen::Index i = 0; i < xi.size(); ++i) xi(i) = n01(rng);
    const Eigen::VectorXd direct = Phi.householderQr().solve(c.model.U1 * xi);
    EXPECT_LT(rel(c.projection_gain * xi, direct), 1e-9) << c.model.name;
    // A static load's quasi-static shape is recovered exactly: U_1 xi = Phi f -> f.
    const Eigen::Vector3d f(0.01, -0.02, 0.005);
    const Eigen::VectorXd xi_f = c.model.U1.colPivHouseholderQr().solve(Phi * f);
    const double fit = (c.model.U1 * xi_f - Phi * f).norm() / (Phi * f).norm();
    if (fit < 1e-6) {
      EXPECT_LT((c.projection_gain * xi_f - f).norm() / f.norm(), 1e-4);
    }
  }
}

// T_ji (MATH.md §8): identity on the diagonal; U_j T_ji U_i^T is the M-orthogonal projection, so
// the residual U_i - U_j T_ji is M-orthogonal to U_j.
TEST(Generate, TransferMatricesAreMOrthogonalProjections) {
  const GeneratedRobot& g = generated();
  const FemModel& m = fixture().model;
  for (std::size_t j = 0; j < g.cases.size(); ++j)
    for (std::size_t i = 0; i < g.cases.size(); ++i) {
      const Eigen::MatrixXd& T = g.transfer[j][i];
      const auto &Ui = g.cases[i].model.U1, &Uj = g.cases[j].model.U1;
      ASSERT_EQ(T.rows(), Uj.cols());
      ASSERT_EQ(T.cols(), Ui.cols());
      if (i == j) {
        EXPECT_EQ(T, Eigen::MatrixXd::Identity(T.rows(), T.cols()));
        continue;
      }
      const Eigen::MatrixXd residual = Uj.transpose() * (m.M * (Ui - Uj * T));
      EXPECT_LT(residual.norm(), 1e-10 * (Uj.transpose() * (m.M * Ui)).norm());
    }
}

// The emitted steady-state gain is the online SteadyStateKalman's for the same default noise.
TEST(Generate, SteadyStateGainSolvesTheDare) {
  for (const auto& c : generated().cases) {
    const Eigen::Index r = c.model.r, q = 3, x = 2 * r + q, m6 = c.HU1.rows();
    Eigen::MatrixXd F = Eigen::MatrixXd::Identity(x, x);
    F.topLeftCorner(2 * r, 2 * r) = c.discrete.A1;
    F.topRightCorner(2 * r, q) = c.discrete.Af;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(2 * m6, x);
    H.block(0, 0, m6, r) = c.HU1;
    H.block(m6, r, m6, r) = c.HU1;
    Eigen::VectorXd qd(x);
    qd << c.Qz_diagonal, c.Cf_diagonal;
    const Eigen::MatrixXd Q = qd.asDiagonal(), R = c.R_diagonal.asDiagonal();
    // Iterate the Riccati recursion from the gain's own covariance to check the fixed point.
    const proprio::DareSolution d = proprio::solve_filter_dare(F, H, Q, R);
    ASSERT_EQ(d.status, proprio::Status::ok);
    const Eigen::MatrixXd P = d.P_prior;
    const Eigen::MatrixXd S = H * P * H.transpose() + R;
    const Eigen::MatrixXd Pn = F * (P - P * H.transpose() * S.ldlt().solve(H * P)) * F.transpose() + Q;
    EXPECT_LT(rel(Pn, P), 1e-8);
    EXPECT_LT(rel(c.steady_state_gain, P * H.transpose() * S.inverse()), 1e-8) << c.model.name;
  }
}

TEST(Generate, DefaultNoiseFollowsThePlateSizeAndTheForceScale) {
  const GeneratedRobot& g = generated();
  for (const auto& c : g.cases) {
    for (std::size_t i = 0; i < g.plates.size(); ++i) {
      const double sd = g.noise.orientation_std_rad * g.plates[i].size();
      const double sv = g.noise.rate_std_rad_s * g.plates[i].size();
      EXPECT_DOUBLE_EQ(c.R_diagonal(12 + 6 * static_cast<int>(i)), sd * sd);
      EXPECT_DOUBLE_EQ(c.R_diagonal(6 * static_cast<int>(i)), sv * sv);
    }
    // f0_k moves the farthest node by 5% of L.
    for (int k = 0; k < 3; ++k) {
      const Eigen::VectorXd u = c.Phi.col(k) * c.force_scale(k);
      double dmax = 0.0;
      for (int node = 0; node < fixture().model.mesh.node_count(); ++node) {
        Eigen::Vector3d d = Eigen::Vector3d::Zero();
        for (int a = 0; a < 3; ++a) {
          const int f = fixture().model.free_of_global[3 * node + a];
          if (f >= 0) d(a) = u(f);
        }
        dmax = std::max(dmax, d.norm());
      }
      EXPECT_NEAR(dmax, 0.05 * g.length, 1e-12);
    }
  }
  EXPECT_NEAR(g.length, std::sqrt(0.08 * 0.08 + 0.005 * 0.005 * 2), 1e-3);
}

// The model error (docs/codegen.md, "Model error"): the full model's step response minus the
// reduced model's at the sensors (PmiSimulator as the full model), summed over the lags with the
// force random walk's C_f, plus b^2 S S^T per IMU for a gyro bias b.
TEST(Generate, ModelErrorIsTheReducedModelsStepResponseErrorAndTheGyroBias) {
  const GeneratedRobot& g = generated();
  const FemModel& model = fixture().model;
  const SparseMatrix H = imu_measurement_matrix(model, g.plates);
  const Eigen::Index m6 = H.rows();
  const double horizon = 0.05;
  const std::vector<Eigen::MatrixXd> R0 = model_error_covariances(model, H, g.cases, g.plates, 0.0, true, horizon);
  ASSERT_EQ(R0.size(), g.cases.size());
  const GeneratedCase& c = g.cases[1];
  const Eigen::MatrixXd D = c.static_response - c.HU1 * c.model.Kr.llt().solve(c.model.Br_f);
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(2 * m6, 2 * m6);
  for (int k = 0; k < c.model.force_inputs; ++k) {
    PmiSimulator sim(model, model.contact_index(c.model.name));
    Eigen::VectorXd z = Eigen::VectorXd::Zero(2 * c.model.r);
    for (long j = 0; j < std::lround(horizon / c.model.dt); ++j) {
      sim.step(c.force_basis.col(k), Eigen::VectorXd());
      z = c.discrete.A1 * z + c.discrete.Af.col(k);
      Eigen::VectorXd e(2 * m6);
      e << H * sim.v() - c.HU1 * z.head(c.model.r), H * sim.x() - c.HU1 * z.tail(c.model.r) - D.col(k);
      expected += c.Cf_diagonal(k) * e * e.transpose();
    }
  }
  EXPECT_GT(expected.topLeftCorner(m6, m6).trace(), 0.0);
  EXPECT_LT(rel(R0[1], expected), 1e-8);
  EXPECT_LT(rel(c.model_error_R, model_error_covariances(model, H, g.cases, g.plates, g.noise.gyro_bias_rad_s, true)[1]), 1e-12);
  // the gyro bias turns each plate's rate rows: b^2 S S^T, S = [e_a x p_ij; e_a x p_jk]
  const double b = 1e-3;
  const Eigen::MatrixXd Rb = model_error_covariances(model, H, g.cases, g.plates, b, true, horizon)[1] - R0[1];
  for (std::size_t i = 0; i < g.plates.size(); ++i) {
    Eigen::Matrix<double, 6, 3> S;
    for (int e = 0; e < 3; ++e) S.col(e) << Eigen::Vector3d::Unit(e).cross(g.plates[i].p_ij), Eigen::Vector3d::Unit(e).cross(g.plates[i].p_jk);
    const Eigen::Index o = 6 * static_cast<Eigen::Index>(i);
    EXPECT_LT(rel(Rb.block(o, o, 6, 6), b * b * S * S.transpose()), 1e-9);
  }
  EXPECT_LT(Rb.bottomRows(m6).norm(), 1e-12 * Rb.norm());  // displacement rows untouched
  EXPECT_THROW(model_error_covariances(model, H.topRows(6), g.cases, g.plates, 0.0, true), GenerateError);
}

TEST(Generate, ASingleImuForRSixIsRefusedWithTheObservabilityReport) {
  const std::string yaml = robot_yaml(kOneImu);
  const RobotSpec robot = parse_robot(yaml);
  try {
    (void)generate(robot, fixture().model, yaml);
    FAIL() << "an unobservable configuration was accepted";
  } catch (const GenerateError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("unobservable"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rank 3 of r = 6"), std::string::npos) << msg;
    EXPECT_NE(msg.find("at least 2 IMUs"), std::string::npos) << msg;
    EXPECT_NE(msg.find("--allow-unobservable"), std::string::npos) << msg;
  }
}

TEST(Generate, AllowUnobservableMarksTheSensorSet) {
  const std::string yaml = robot_yaml(kOneImu);
  const RobotSpec robot = parse_robot(yaml);
  GenerateOptions o;
  o.allow_unobservable = true;
  const GeneratedRobot g = generate(robot, fixture().model, yaml, o);
  ASSERT_FALSE(g.cases.empty());
  EXPECT_FALSE(g.cases[0].observability.observable());
  const auto files = emit_headers(g, false);
  const auto it = std::find_if(files.begin(), files.end(), [](const EmittedFile& f) { return f.path.filename() == "tip.hpp"; });
  ASSERT_NE(it, files.end());
  EXPECT_NE(it->text.find("static constexpr bool observable = false;"), std::string::npos);
}

TEST(Generate, ForceDirectionsOutsideTheReducedMotionAreRemovedFromTheForceBasis) {
  // Every direction reaches the r = 6 motion: the basis is the identity (components stay x, y, z).
  for (const auto& c : generated().cases) {
    EXPECT_EQ(c.model.force_inputs, 3) << c.model.name;
    EXPECT_TRUE(c.force_basis.isIdentity()) << c.model.name;
    EXPECT_EQ(c.removed_force_directions.cols(), 0) << c.model.name;
  }
  // A case whose contact cannot push along one direction (Af and Brf see only fx and fy + 2 fz):
  // that direction is removed from the estimated force basis (MATH.md §7).
  GeneratedCase c = generated().cases.front();
  const Eigen::Index r = c.model.r;
  Eigen::Matrix3d mix;  // columns: what fx, fy, fz do; fz acts as 2 fy
  mix << 1, 0, 0, 0, 1, 2, 0, 0, 0;
  const Eigen::MatrixXd Brf_contact = c.model.Br_f * mix, Af_contact = c.discrete.Af * mix;
  c.model.Br_f = Brf_contact;
  c.discrete.Af = Af_contact;
  c.observability = analyze_observability(c.HU1, c.discrete.A1, c.discrete.Af, generated().rates);
  restrict_to_observable_forces(c, generated().rates);
  ASSERT_EQ(c.model.force_inputs, 2);
  ASSERT_EQ(c.force_basis.rows(), 3);
  ASSERT_EQ(c.force_basis.cols(), 2);
  ASSERT_EQ(c.removed_force_directions.cols(), 1);
  EXPECT_TRUE((c.force_basis.transpose() * c.force_basis).isIdentity(1e-12));
  EXPECT_LT((c.force_basis.transpose() * c.removed_force_directions).norm(), 1e-12);
  // The removed direction is the one with no effect, (0, 2, -1)/sqrt 5 up to sign ...
  EXPECT_NEAR(std::abs(c.removed_force_directions.col(0).dot(Eigen::Vector3d(0, 2, -1).normalized())), 1.0, 1e-9);
  // ... and the reduced model in the basis reproduces every contact force's effect: Af B B^T = Af.
  EXPECT_EQ(c.discrete.Af.cols(), 2);
  EXPECT_LT(rel(c.discrete.Af * c.force_basis.transpose(), Af_contact), 1e-12);
  EXPECT_LT(rel(c.model.Br_f * c.force_basis.transpose(), Brf_contact), 1e-12);
  EXPECT_EQ(c.observability.augmented_dim, 2 * r + 2);
  EXPECT_NE(c.observability.describe().find("2 of 3 force directions observable"), std::string::npos) << c.observability.describe();
  // No direction at all: a clear error.
  GeneratedCase none = generated().cases.front();
  none.discrete.Af.setZero();
  none.model.Br_f.setZero();
  none.observability = analyze_observability(none.HU1, none.discrete.A1, none.discrete.Af, generated().rates);
  try {
    restrict_to_observable_forces(none, generated().rates);
    FAIL() << "a case without any observable force direction was accepted";
  } catch (const GenerateError& e) {
    EXPECT_NE(std::string(e.what()).find("no contact-force direction reaches the reduced motion"), std::string::npos) << e.what();
  }
}

TEST(Generate, CaseNamesMustBeUsableIdentifiers) {
  const std::string yaml = robot_yaml(kTwoImus, "[{name: info, region: {plane: {point: [0, 0, 0.08], normal: [0, 0, 1]}}}]");
  try {
    (void)parse_robot(yaml);
    FAIL() << "a case named info was accepted";
  } catch (const RobotFileError& e) {
    EXPECT_NE(std::string(e.what()).find("contact case 'info' at 'contacts[0].name' cannot name generated code"), std::string::npos)
        << e.what();
  }
  RobotSpec robot = parse_robot(robot_yaml(kTwoImus));  // one built in code: generate() refuses it
  robot.contacts[1].name = "info";
  EXPECT_THROW((void)generate(robot, fixture().model, fixture().yaml), GenerateError);
}

TEST(Emit, LayoutBannerAndNoMachineSpecificText) {
  const auto files = emit_headers(generated(), true);
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f.path.generic_string());
  const std::vector<std::string> expected = {
      "proprio/robots/emit_bar/emit_bar.hpp", "proprio/robots/emit_bar/info.hpp",      "proprio/robots/emit_bar/cases.hpp",
      "proprio/robots/emit_bar/mid.hpp",      "proprio/robots/emit_bar/tip.hpp",       "proprio/robots/emit_bar/full/mesh.hpp",
      "proprio/robots/emit_bar/full/mid.hpp", "proprio/robots/emit_bar/full/tip.hpp"};
  EXPECT_EQ(names, expected);
  for (const auto& f : files) {
    EXPECT_NE(f.text.find("DO NOT EDIT"), std::string::npos) << f.path;
    EXPECT_NE(f.text.find(generated().source_hash), std::string::npos) << f.path;
    EXPECT_EQ(f.text.find("/work/"), std::string::npos) << f.path << " holds an absolute path";
    EXPECT_EQ(f.text.find("nan"), std::string::npos) << f.path;
  }
  // The loop's headers do not hold U_1's n rows.
  const std::size_t loop_bytes = files[3].text.size();
  const std::size_t full_bytes = files[6].text.size();
  EXPECT_LT(loop_bytes, full_bytes);
}

// A robot file's name is free text: in the banner and in info::source_file it is escaped, so a
// newline cannot start a directive and a quote cannot end the literal.
TEST(Emit, TheRobotFilesNameCannotLeaveItsCommentOrLiteral) {
  GeneratedRobot g = generated();
  g.source_name = "x\n#error injected\"; int y = 1; //\\?\?/ \xc3\xa9.yaml";
  for (const EmittedFile& f : emit_headers(g, false)) {
    std::istringstream lines(f.text);
    std::string line;
    while (std::getline(lines, line))
      if (line.rfind('#', 0) == 0) {
        EXPECT_TRUE(line == "#pragma once" || line.rfind("#include ", 0) == 0) << f.path << ": " << line;
      }
    EXPECT_NE(f.text.find("// Generated by proprio generate (format 1) from x\\012#error injected\\\"; int y = 1; //\\\\\\?\\?/ \\303\\251.yaml ("),
              std::string::npos)
        << f.path;
  }
  const std::string info = emit_headers(g, false)[1].text;
  EXPECT_NE(info.find("source_file = \"x\\012#error injected\\\"; int y = 1; //\\\\\\?\\?/ \\303\\251.yaml\";"), std::string::npos)
      << info.substr(0, 2000);
}

TEST(Emit, SameInputGivesTheSameBytes) {
  const auto a = emit_headers(generated(), true);
  const GeneratedRobot again = generate(fixture().robot, fixture().model, fixture().yaml);
  const auto b = emit_headers(again, true);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(a[i].text == b[i].text) << a[i].path;
}

// The emitted numbers are the computed doubles exactly (shortest round-trip text).
TEST(Emit, NumbersRoundTripExactly) {
  const auto files = emit_headers(generated(), false);
  const GeneratedCase& c = generated().cases[1];
  const std::string& text = files[4].text;  // tip.hpp
  const auto at = text.find("A1() {");
  ASSERT_NE(at, std::string::npos);
  const auto open = text.find('{', text.find("d[", at));
  std::istringstream in(text.substr(open + 1, text.find('}', open) - open - 1));
  std::vector<double> values;
  std::string tok;
  while (std::getline(in, tok, ',')) values.push_back(std::stod(tok));
  ASSERT_EQ(values.size(), static_cast<std::size_t>(c.discrete.A1.size()));
  for (std::size_t i = 0; i < values.size(); ++i) ASSERT_EQ(values[i], c.discrete.A1.data()[i]) << i;
}

TEST(CompareGenerated, ToleranceIsRelativeToTheMatrixScale) {
  const std::string a = "struct x {\n  static constexpr int r = 6;\n  d[3] = {1, 1e-20, -2.5};\n};\n";
  EXPECT_TRUE(compare_generated(a, a, 1e-9, 0.0).same);
  EXPECT_TRUE(compare_generated(a, "struct x {\n  static constexpr int r = 6;\n  d[3] = {1.0000000001, 3e-20, -2.5};\n};\n", 1e-9, 0.0).same);
  const TextComparison big = compare_generated(a, "struct x {\n  static constexpr int r = 6;\n  d[3] = {1.1, 1e-20, -2.5};\n};\n", 1e-9, 0.0);
  EXPECT_FALSE(big.same);
  EXPECT_NE(big.first_difference.find("line 3"), std::string::npos) << big.first_difference;
  EXPECT_FALSE(compare_generated(a, "struct x {\n  static constexpr int r = 7;\n  d[3] = {1, 1e-20, -2.5};\n};\n", 1e-9, 0.0).same);
  EXPECT_FALSE(compare_generated(a, "struct y {\n  static constexpr int r = 6;\n  d[3] = {1, 1e-20, -2.5};\n};\n", 1e-9, 0.0).same);
  EXPECT_FALSE(compare_generated(a, "struct x {\n  static constexpr int r = 6;\n  d[3] = {1, 1e-20};\n};\n", 1e-9, 0.0).same);
}

TEST(Fnv1a64, KnownVectors) {
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ull);
}

}  // namespace
