#include "proprio/codegen/sensors.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <random>

#include "proprio/codegen/distinguishability.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/imu_synthesis.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/reduce.hpp"
#include "proprio/codegen/robot.hpp"

namespace {

using namespace proprio::codegen;

// A coarse clamped cantilever, 0.01 x 0.01 x 0.1 m, with the contact cases `contacts`.
FemModel cantilever(const std::string& contacts) {
  const RobotSpec robot = parse_robot(R"(name: sensor_bar
geometry: {kind: box, size: [0.01, 0.01, 0.1]}
mesh: {element: tet10, size: 0.005}
material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000, rayleigh: {mass: 2.0, stiffness: 0.001}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
contacts: )" + contacts + "\n");
  return assemble(robot, make_mesh(robot));
}

// The cantilever with a tip contact case.
const FemModel& bar() {
  static const FemModel model = cantilever("[{name: tip, region: {plane: {point: [0, 0, 0.1], normal: [0, 0, 1]}}}]");
  return model;
}

const ReducedModel& bar_reduced() {
  static const ReducedModel reduced = [] {
    RobotReductionOptions options;
    options.reduction.max_order = 6;
    options.reduction.energy = 1.0;
    options.compute_errors = false;
    return reduce_robot(bar(), options).models.at(0);
  }();
  return reduced;
}

// The cantilever loaded on four segments of 25 mm along its length (seg0 at the clamp).
const FemModel& segmented_bar() {
  static const FemModel model = cantilever("[{segments: {axis: z, from: 0.0, to: 0.1, count: 4, prefix: seg}}]");
  return model;
}

// K^-1 A_e f0 of each segment (f0: 5 % of the length at the farthest node in the most compliant direction).
std::vector<Eigen::MatrixXd> segment_static_responses() {
  const FemModel& m = segmented_bar();
  std::vector<Eigen::MatrixXd> out;
  for (const auto& c : m.contacts) {
    const Eigen::MatrixXd Phi = m.K_factor()->solve(Eigen::MatrixXd(c.A_e));
    out.push_back(Phi * static_force_scales(m, Phi, 0.05 * robot_length(m), c.name).minCoeff());
  }
  return out;
}

std::vector<CaseSeparation> separations_with(const std::vector<ImuPlate>& plates) {
  const SparseMatrix H = imu_measurement_matrix(segmented_bar(), plates);
  std::vector<Eigen::MatrixXd> responses;
  for (const auto& S : segment_static_responses()) responses.push_back(H * S);
  return case_separations(responses, plate_noise_variances(plates, 0.0087).asDiagonal().toDenseMatrix());
}

// A pair below one noise sigma for a force of the f0 scale is confusable (kConfusableSeparation).
constexpr double kSeparated = 1.0;

double separation_of(const std::vector<CaseSeparation>& pairs, int a, int b) {
  for (const auto& p : pairs)
    if (p.a == a && p.b == b) return p.separation;
  ADD_FAILURE() << "no pair " << a << ", " << b;
  return 0.0;
}

TEST(CaseSeparations, IdenticalOrScaledResponsesScoreZero) {
  const ImuPlate tip = make_plate(segmented_bar(), "tip", {0.005, 0.0, 0.095});
  const SparseMatrix H = imu_measurement_matrix(segmented_bar(), {tip});
  const Eigen::MatrixXd S = H * segment_static_responses()[3];
  const Eigen::MatrixXd R = plate_noise_variances({tip}, 0.0087).asDiagonal().toDenseMatrix();
  const auto pairs = case_separations({S, S, 3.0 * S}, R);
  ASSERT_EQ(pairs.size(), 3u);
  const double own = (R.diagonal().cwiseSqrt().cwiseInverse().asDiagonal() * S).norm();  // whitened size
  for (const auto& p : pairs) {
    EXPECT_LT(p.separation, 1e-9 * own) << p.a << " / " << p.b;
    EXPECT_LT(p.principal_angle_rad, 1e-6);
  }
}

// MATH.md §11: loads proximal to every IMU turn all plates alike (scale only); an IMU between
// the two segments (z = 25 mm, seg0 | seg1) tells them apart, one within seg0 clearly.
TEST(CaseSeparations, AnImuBetweenTwoSegmentsSeparatesThem) {
  const FemModel& m = segmented_bar();
  const ImuPlate tip = make_plate(m, "tip", {0.005, 0.0, 0.095});
  const auto beyond = separations_with({make_plate(m, "a", {0.005, 0.0, 0.07}), tip});
  const auto between = separations_with({make_plate(m, "a", {0.005, 0.0, 0.025}), tip});
  const auto within = separations_with({make_plate(m, "a", {0.005, 0.0, 0.0125}), tip});
  ASSERT_EQ(beyond.size(), 6u);
  EXPECT_GT(separation_of(between, 0, 1), 20.0 * separation_of(beyond, 0, 1));
  EXPECT_GT(separation_of(within, 0, 1), kSeparated);
  EXPECT_LT(separation_of(beyond, 0, 1), 0.05 * kSeparated);
  for (std::size_t k = 1; k < beyond.size(); ++k) EXPECT_LE(beyond[k - 1].separation, beyond[k].separation);  // worst first
  EXPECT_THROW(case_separations({Eigen::MatrixXd::Ones(6, 3)}, Eigen::MatrixXd::Identity(5, 5)), Error);
  EXPECT_THROW(case_separations({Eigen::MatrixXd::Ones(6, 3)}, -Eigen::MatrixXd::Identity(6, 6)), Error);
}

TEST(ImuPlate, ThreeNonCollinearUnclampedSurfaceNodesNearTheSite) {
  const Eigen::Vector3d site(0.005, 0.01, 0.05);
  const ImuPlate plate = make_plate(bar(), "imu", site);
  EXPECT_LT(plate.nodes[0], plate.nodes[1]);
  EXPECT_LT(plate.nodes[1], plate.nodes[2]);
  const auto& X = bar().mesh.nodes;
  for (int n : plate.nodes) {
    EXPECT_GE(bar().free_of_global[3 * n], 0) << "plate node is clamped";
    EXPECT_LT((X.col(n) - site).norm(), 0.006) << "plate node far from the site";
  }
  EXPECT_GT(plate.p_ij.cross(plate.p_jk).norm(), 0.1 * plate.p_ij.norm() * plate.p_jk.norm());
  EXPECT_EQ(plate.p_ij, X.col(plate.nodes[0]) - X.col(plate.nodes[1]));
  EXPECT_GT(plate.size(), 0.0);
}

TEST(ImuPlate, ASiteNextToTheClampIgnoresClampedNodes) {
  const ImuPlate plate = make_plate(bar(), "imu", Eigen::Vector3d(0.005, 0.01, 0.0));
  for (int n : plate.nodes) EXPECT_GE(bar().free_of_global[3 * n], 0);
}

// A rigid rotation of the whole bar about its clamp: H u = (R - I)[p_ij; p_jk] exactly (eq. 4.2-4.3).
TEST(MeasurementMatrix, RigidRotationGivesRotatedRelativeVectors) {
  const FemModel& m = bar();
  const std::vector<ImuPlate> plates = {make_plate(m, "a", {0.005, 0.01, 0.05}), make_plate(m, "b", {0.0, 0.005, 0.1})};
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.03, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
  Eigen::VectorXd u(m.n());
  for (int i = 0; i < m.n(); ++i) {
    const int g = m.global_of_free[i];
    u(i) = ((R - Eigen::Matrix3d::Identity()) * m.mesh.nodes.col(g / 3))(g % 3);
  }
  const SparseMatrix H = measurement_matrix(m, plates);
  ASSERT_EQ(H.rows(), 12);
  ASSERT_EQ(H.cols(), m.n());
  const Eigen::VectorXd y = H * u;
  for (std::size_t k = 0; k < plates.size(); ++k) {
    EXPECT_LT((y.segment<3>(6 * k) - (R - Eigen::Matrix3d::Identity()) * plates[k].p_ij).norm(), 1e-15);
    EXPECT_LT((y.segment<3>(6 * k + 3) - (R - Eigen::Matrix3d::Identity()) * plates[k].p_jk).norm(), 1e-15);
  }
  // Small rotations lie in the rigid range: the projected H changes them only to second order.
  const Eigen::VectorXd yp = imu_measurement_matrix(m, plates) * u;
  EXPECT_LT((yp - y).norm(), 0.05 * y.norm());
}

TEST(MeasurementMatrix, RigidProjectorIsTheLinearizedKabschFitOfThePlate) {
  const FemModel& m = bar();
  const ImuPlate plate = make_plate(m, "a", {0.005, 0.01, 0.05});
  const Eigen::Matrix<double, 6, 6> P = rigid_projector(plate);
  EXPECT_LT((P * P - P).norm(), 1e-12);
  EXPECT_NEAR(P.trace(), 3.0, 1e-12);
  // theta x p is kept exactly.
  const Eigen::Vector3d theta(0.1, -0.2, 0.3);
  Eigen::Matrix<double, 6, 1> rot;
  rot << theta.cross(plate.p_ij), theta.cross(plate.p_jk);
  EXPECT_LT((P * rot - rot).norm(), 1e-12 * rot.norm());
  // A small rotation plus a strain of the plate: P of the raw rows is the rotation the IMU's
  // orientation (Kabsch, plate_motion) reads, to second order in the motion. An orthogonal
  // projector in the raw rows' metric misses by the strain's first-order share.
  const Eigen::Vector3d small = 1e-5 * Eigen::Vector3d(1.0, -2.0, 0.5);
  const double strain = 2e-5;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(m.n());
  const Eigen::Vector3d centroid = (m.mesh.nodes.col(plate.nodes[0]) + m.mesh.nodes.col(plate.nodes[1]) +
                                    m.mesh.nodes.col(plate.nodes[2])) / 3.0;
  const Eigen::Matrix3d stretch = Eigen::Vector3d(1.0, -0.4, 0.7).asDiagonal();
  for (int t = 0; t < 3; ++t) {
    const int node = plate.nodes[static_cast<std::size_t>(t)];
    const Eigen::Vector3d c = m.mesh.nodes.col(node) - centroid;
    const Eigen::Vector3d d = small.cross(c) + strain * (stretch * c) + Eigen::Vector3d(2e-6, 0, -1e-6);
    for (int k = 0; k < 3; ++k) {
      const int i = m.free_of_global[3 * node + k];
      ASSERT_GE(i, 0);
      u(i) = d(k);
    }
  }
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.n());
  const Eigen::AngleAxisd kabsch(plate_motion(m, plate, u, zero, zero).rotation);
  const Eigen::Vector3d theta_k = kabsch.angle() * kabsch.axis();
  Eigen::Matrix<double, 6, 1> read;
  read << theta_k.cross(plate.p_ij), theta_k.cross(plate.p_jk);
  const Eigen::Matrix<double, 6, 1> raw = measurement_matrix(m, {plate}) * u;
  const Eigen::Matrix<double, 6, 1> projected = P * raw;
  EXPECT_LT((projected - read).norm(), 1e-3 * read.norm());
  // The orthogonal projector of the raw rows (a fit in their own metric) misses by the strain's
  // first-order share: the check above tells the two fits apart.
  auto skew = [](const Eigen::Vector3d& v) {
    Eigen::Matrix3d S;
    S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return S;
  };
  Eigen::Matrix<double, 6, 3> A;
  A << -skew(plate.p_ij), -skew(plate.p_jk);
  const Eigen::Matrix<double, 6, 1> orthogonal = A * (A.transpose() * A).ldlt().solve(A.transpose() * raw);
  EXPECT_GT((orthogonal - read).norm(), 1e-2 * read.norm());
}

TEST(Observability, OneImuCannotObserveSixModesTwoCan) {
  const FemModel& m = bar();
  const ReducedModel& red = bar_reduced();
  ASSERT_EQ(red.r, 6);
  const auto d = discretize(red);
  const auto one = analyze_observability(imu_measurement_matrix(m, {make_plate(m, "a", {0.005, 0.01, 0.1})}) * red.U1,
                                         d.A1, d.Af);
  EXPECT_FALSE(one.observable()) << one.describe();
  EXPECT_LE(one.hu1_rank, 3);
  EXPECT_NE(one.describe().find("not observable"), std::string::npos);
  const auto two = analyze_observability(
      imu_measurement_matrix(m, {make_plate(m, "a", {0.005, 0.01, 0.05}), make_plate(m, "b", {0.0, 0.005, 0.1})}) *
          red.U1,
      d.A1, d.Af);
  EXPECT_TRUE(two.observable()) << two.describe();
  EXPECT_EQ(two.augmented_dim, 2 * 6 + 3);
  EXPECT_EQ(two.observable_force_basis.cols() + two.unobservable_force_directions.cols(), 3);
}

TEST(Observability, ForceDirectionsInTheNullSpaceOfAfAreReported) {
  // r = 1: the force's z component does not enter (Af's third column is zero).
  Eigen::MatrixXd hu1(6, 1);
  hu1 << 1, 0, 0, 0, 0, 0;
  Eigen::MatrixXd A1(2, 2);
  A1 << 0.9, -0.1, 0.05, 0.99;
  Eigen::MatrixXd Af(2, 3);
  Af << 0.1, 0.2, 0.0, 0.05, 0.1, 0.0;
  const auto rep = analyze_observability(hu1, A1, Af);
  EXPECT_TRUE(rep.observable());
  ASSERT_EQ(rep.unobservable_force_directions.cols(), 2);  // rank(Af) = 1
  EXPECT_EQ(rep.observable_force_basis.cols(), 1);
  // z is unobservable: it lies in the span of the unobservable directions.
  const Eigen::MatrixXd& N = rep.unobservable_force_directions;
  EXPECT_NEAR((N * N.transpose() * Eigen::Vector3d::UnitZ()).norm(), 1.0, 1e-12);
  // The observable direction is Af's row space: (1, 2, 0) / sqrt 5.
  EXPECT_NEAR(std::abs(rep.observable_force_basis.col(0).dot(Eigen::Vector3d(1, 2, 0).normalized())), 1.0, 1e-12);
  EXPECT_LT(rep.augmented_rank, rep.augmented_dim);
}

TEST(Observability, GramianMatchesTheSeriesAndRejectsAnUnstableModel) {
  Eigen::MatrixXd A1(2, 2);
  A1 << 0.95, 0.1, -0.1, 0.9;
  Eigen::MatrixXd hu1(6, 1);
  hu1 << 1, 2, 0, 0, 1, 0;
  const Eigen::MatrixXd W = observability_gramian(A1, hu1, true);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(12, 2);
  C.block(0, 0, 6, 1) = hu1;
  C.block(6, 1, 6, 1) = hu1;
  Eigen::MatrixXd series = Eigen::MatrixXd::Zero(2, 2), Ak = Eigen::MatrixXd::Identity(2, 2);
  for (int k = 0; k < 5000; ++k) {
    series += Ak.transpose() * C.transpose() * C * Ak;
    Ak = A1 * Ak;
  }
  EXPECT_LT((W - series).norm(), 1e-10 * series.norm());
  Eigen::MatrixXd unstable = A1;
  unstable(0, 0) = 1.2;
  EXPECT_THROW(observability_gramian(unstable, hu1, true), Error);
}

TEST(Placement, BeatsRandomPlacementsAndIsObservable) {
  const FemModel& m = bar();
  const ReducedModel& red = bar_reduced();
  const auto d = discretize(red);
  const std::vector<PlacementCase> cases = {{red.U1, d.A1, {}}};
  const auto candidates = surface_candidates(m, 60);
  ASSERT_EQ(candidates.size(), 60u);
  const Placement placed = place_imus(m, cases, 2, candidates);
  ASSERT_EQ(placed.plates.size(), 2u);
  EXPECT_GT(placed.sigma_min, 0.0);
  EXPECT_NEAR(placement_sigma_min(m, cases[0], placed.plates), placed.sigma_min, 1e-9 * placed.sigma_min);
  const auto rep = analyze_observability(imu_measurement_matrix(m, placed.plates) * red.U1, d.A1, d.Af);
  EXPECT_TRUE(rep.observable()) << rep.describe();
  // With 60 candidates there are 1770 pairs, so the search was exhaustive: no random pair beats it.
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, candidates.size() - 1);
  for (int trial = 0; trial < 20; ++trial) {
    const std::size_t a = pick(rng), b = pick(rng);
    if (a == b) continue;
    std::vector<ImuPlate> random = {make_plate(m, "a", candidates[a]), make_plate(m, "b", candidates[b])};
    if (random[0].nodes == random[1].nodes) continue;
    EXPECT_LE(placement_sigma_min(m, cases[0], random), placed.sigma_min * (1 + 1e-9));
  }
  ASSERT_FALSE(placed.alternatives.empty());
  EXPECT_LE(placed.alternatives.front().second, placed.sigma_min);
}

// Placement for identification (MATH.md §11) keeps the rank condition and improves the worst
// pair over the observability placement; every subset of 30 candidates is scored (435 pairs).
TEST(Placement, ForIdentificationImprovesTheWorstPairAndKeepsTheRankCondition) {
  const FemModel& m = segmented_bar();
  RobotReductionOptions options;
  options.reduction.max_order = 6;
  options.compute_errors = false;
  const ReductionResult reduced = reduce_robot(m, options);
  const std::vector<Eigen::MatrixXd> responses = segment_static_responses();
  std::vector<PlacementCase> cases;
  for (std::size_t k = 0; k < reduced.models.size(); ++k)
    cases.push_back({reduced.models[k].U1, discretize(reduced.models[k]).A1, responses[k]});
  const auto candidates = surface_candidates(m, 30);
  const Placement observability = place_imus(m, cases, 2, candidates);
  const Placement identification = place_imus(m, cases, 2, candidates, true, PlacementObjective::identification, 0.0087);
  EXPECT_TRUE(identification.rank_condition);
  const double before = separations_with(observability.plates).front().separation;
  const double after = separations_with(identification.plates).front().separation;
  EXPECT_NEAR(identification.worst_separation, after, 1e-9 * after);
  EXPECT_GT(after, 1.5 * before) << "observability placement's worst pair " << before;
  EXPECT_THROW(place_imus(m, cases, 2, candidates, true, PlacementObjective::identification, 0.0), Error);
  std::vector<PlacementCase> without = cases;
  without[0].static_response.resize(0, 0);
  EXPECT_THROW(place_imus(m, without, 2, candidates, true, PlacementObjective::identification, 0.0087), Error);
}

TEST(Placement, BadRequestsAreClearErrors) {
  const ReducedModel& red = bar_reduced();
  const std::vector<PlacementCase> cases = {{red.U1, discretize(red).A1, {}}};
  EXPECT_THROW(place_imus(bar(), cases, 0, surface_candidates(bar(), 10)), Error);
  EXPECT_THROW(place_imus(bar(), cases, 3, {Eigen::Vector3d(0.005, 0.01, 0.05)}), Error);
  EXPECT_THROW(place_imus(bar(), {}, 1, surface_candidates(bar(), 10)), Error);
}

TEST(RotationVisibility, GravityAxisIsUnseen) {
  const auto v = rotation_visibility(Eigen::Vector3d(0, 0, -9.81));
  EXPECT_NEAR(std::abs(v.unseen_by_accelerometer.z()), 1.0, 1e-15);
  ASSERT_EQ(v.seen_by_accelerometer.size(), 2u);
  for (const auto& a : v.seen_by_accelerometer) {
    EXPECT_NEAR(a.norm(), 1.0, 1e-15);
    EXPECT_NEAR(a.dot(v.unseen_by_accelerometer), 0.0, 1e-15);
  }
  EXPECT_NEAR(v.seen_by_accelerometer[0].dot(v.seen_by_accelerometer[1]), 0.0, 1e-15);
  EXPECT_THROW(rotation_visibility(Eigen::Vector3d::Zero()), Error);
}

// IMU placement on a built-in robot (issue 5): the PneuNet of examples/robots at its default mesh,
// reduced as the robot file says. Suite *Long: label "long" (meshing and reducing the 7,329-dof model).
TEST(PlacementOnBuiltInRobotLong, PneuNetPlacementBeatsItsFileSitesAndRandomSitesAndIsObservable) {
  const RobotSpec robot = load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/pneunet.yaml");
  const FemModel model = assemble(robot, make_mesh(robot));
  RobotReductionOptions options = robot_reduction_options(robot);
  options.compute_errors = false;
  const ReducedModel red = reduce_robot(model, options).models.at(0);
  const ReducedDiscreteModel d = discretize(red);
  const std::vector<PlacementCase> cases = {{red.U1, d.A1, {}}};
  const int count = static_cast<int>(robot.sensors.imus.size());
  ASSERT_EQ(count, 3);
  const std::vector<Eigen::Vector3d> candidates = surface_candidates(model, 40);  // 9,880 triples: exhaustive
  const Placement placed = place_imus(model, cases, count, candidates);
  ASSERT_EQ(placed.plates.size(), 3u);

  const auto report = analyze_observability(imu_measurement_matrix(model, placed.plates) * red.U1, d.A1, d.Af);
  EXPECT_TRUE(report.observable()) << report.describe();

  std::vector<ImuPlate> file_sites;
  for (const auto& imu : robot.sensors.imus) file_sites.push_back(make_plate(model, imu.name, imu.at));
  EXPECT_GE(placed.sigma_min, placement_sigma_min(model, cases[0], file_sites) * (1 - 1e-9));

  std::mt19937 rng(5);
  std::uniform_int_distribution<std::size_t> pick(0, candidates.size() - 1);
  int compared = 0;
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<ImuPlate> random;
    for (int i = 0; i < count; ++i) random.push_back(make_plate(model, "r" + std::to_string(i), candidates[pick(rng)]));
    if (random[0].nodes == random[1].nodes || random[1].nodes == random[2].nodes || random[0].nodes == random[2].nodes) continue;
    EXPECT_LE(placement_sigma_min(model, cases[0], random), placed.sigma_min * (1 + 1e-9));
    ++compared;
  }
  EXPECT_GT(compared, 20);
}

}  // namespace
