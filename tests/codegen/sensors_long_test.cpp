// IMU placement on a built-in robot (issue 5): the PneuNet of examples/robots at its default mesh,
// reduced as the robot file says. Label "long" (meshing and reducing the 7,329-dof model).
#include <gtest/gtest.h>

#include <random>

#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/reduce.hpp"
#include "proprio/codegen/robot.hpp"
#include "proprio/codegen/sensors.hpp"

namespace {

using namespace proprio::codegen;

TEST(PlacementOnBuiltInRobot, PneuNetPlacementBeatsItsFileSitesAndRandomSitesAndIsObservable) {
  const RobotSpec robot = load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/pneunet.yaml");
  const FemModel model = assemble(robot, make_mesh(robot));
  RobotReductionOptions options = robot_reduction_options(robot);
  options.compute_errors = false;
  const ReducedModel red = reduce_robot(model, options).models.at(0);
  const ReducedDiscreteModel d = discretize(red);
  const std::vector<PlacementCase> cases = {{red.U1, d.A1}};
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
