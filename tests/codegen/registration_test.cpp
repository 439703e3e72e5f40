// Marker registration (registration.hpp): the sites file, the rigid fit, its robustness to wrong
// markers, the marker operator T_m S_m.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>

#include "proprio/codegen/registration.hpp"
#include "sim_test_models.hpp"
#include "support/error_message.hpp"
#include "support/scratch_files.hpp"

using namespace proprio::codegen;
using proprio::codegen::test::error_message;

namespace {


/// Ten sites in a 0.1 m box and the rest frame seen by a camera: p_camera = R^T (p - t) plus
/// Gaussian noise, with R 10 degrees about (1, 2, 3) and t of 50 mm.
struct Scene {
  std::vector<MarkerSite> sites;
  MarkerRecord record;
  RigidTransform truth;
};

Scene scene(double noise, unsigned seed) {
  Scene s;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 0.1);
  std::normal_distribution<double> n(0.0, noise);
  s.truth.rotation = Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  s.truth.translation = Eigen::Vector3d(0.03, -0.04, 0.0);
  s.record.t = {0.0};
  s.record.positions.resize(30, 1);
  for (int j = 0; j < 10; ++j) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    s.sites.push_back({"m" + std::to_string(j), p});
    s.record.markers.push_back("m" + std::to_string(j));
    s.record.positions.col(0).segment<3>(3 * j) =
        s.truth.rotation.transpose() * (p - s.truth.translation) + Eigen::Vector3d(n(rng), n(rng), n(rng));
  }
  return s;
}

}  // namespace

TEST(FitRigid, RecoversARotationAndTranslationExactly) {
  const Scene s = scene(0.0, 1);
  Eigen::Matrix3Xd from(3, 10), to(3, 10);
  for (int j = 0; j < 10; ++j) {
    from.col(j) = s.record.positions.col(0).segment<3>(3 * j);
    to.col(j) = s.sites[static_cast<std::size_t>(j)].at;
  }
  const RigidTransform t = fit_rigid(from, to);
  EXPECT_LT((t.rotation - s.truth.rotation).norm(), 1e-12);
  EXPECT_LT((t.translation - s.truth.translation).norm(), 1e-12);
  EXPECT_NEAR(t.rotation.determinant(), 1.0, 1e-12);
  Eigen::Matrix3Xd line(3, 3);
  line << 0, 1, 2, 0, 1, 2, 0, 1, 2;
  EXPECT_EQ(error_message([&] { fit_rigid(line, line); }), "fit_rigid: the points lie on one line (no rotation about it is determined)");
}

TEST(RegisterMarkers, TwoSwappedMarkersAreFoundAndLeftOut) {
  for (unsigned seed = 2; seed < 7; ++seed) {
    Scene s = scene(0.5e-3, seed);
    auto col = [&](int j) { return s.record.positions.col(0).segment<3>(3 * j); };
    const Eigen::Vector3d p3 = col(3);
    col(3) = col(8);
    col(8) = p3;
    const Registration r = register_markers(s.record, s.sites);
    EXPECT_FALSE(r.inlier[3]) << seed;
    EXPECT_FALSE(r.inlier[8]) << seed;
    for (int j : {0, 1, 2, 4, 5, 6, 7, 9}) EXPECT_TRUE(r.inlier[static_cast<std::size_t>(j)]) << seed << " " << j;
    // 8 markers with 0.5 mm noise: the map within a millimetre and a few mrad
    EXPECT_LT((r.camera_to_model.translation - s.truth.translation).norm(), 1.5e-3) << seed;
    EXPECT_LT(Eigen::AngleAxisd(r.camera_to_model.rotation.transpose() * s.truth.rotation).angle(), 0.02) << seed;
    EXPECT_GT(r.rms, 0.2e-3) << seed;
    EXPECT_LT(r.rms, 1.5e-3) << seed;
  }
}

TEST(RegisterMarkers, RefusesWithNames) {
  Scene s = scene(0.0, 9);
  auto col = [&](int j) { return s.record.positions.col(0).segment<3>(3 * j); };
  col(2) += Eigen::Vector3d(0.05, 0, 0);
  col(7) += Eigen::Vector3d(0, 0.05, 0);
  RegistrationOptions one;
  one.max_outliers = 1;
  const std::string e = error_message([&] { register_markers(s.record, s.sites, one); });
  EXPECT_EQ(e.substr(0, e.find(": `")), "marker registration: 2 markers lie farther than 0.005 m from their sites after the fit, more than the 1 allowed");
  EXPECT_NE(e.find("`m2` ("), std::string::npos) << e;
  EXPECT_NE(e.find("`m7` ("), std::string::npos) << e;
  std::vector<MarkerSite> missing(s.sites.begin(), s.sites.end() - 1);
  EXPECT_EQ(error_message([&] { register_markers(s.record, missing); }), "marker registration: no site for marker `m9`");
  s.record.positions.col(0).tail(24).setConstant(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(error_message([&] { register_markers(s.record, s.sites); }),
            "marker registration: 2 markers seen in rest frame 0, at least 3 needed");
}

TEST(MarkerSites, RoundTripAndBadLines) {
  const Scene s = scene(0.0, 3);
  const proprio::test::ScratchFolder dir("proprio_registration_test");
  const auto file = dir / "sites.txt";
  write_marker_sites(file, s.sites);
  const std::vector<MarkerSite> back = read_marker_sites(file);
  std::filesystem::remove(file);
  ASSERT_EQ(back.size(), s.sites.size());
  for (std::size_t j = 0; j < back.size(); ++j) {
    EXPECT_EQ(back[j].name, s.sites[j].name);
    EXPECT_EQ(back[j].at, s.sites[j].at);
  }
  auto parse = [](const std::string& text) {
    std::istringstream in(text);
    return parse_marker_sites(in, "sites.txt");
  };
  EXPECT_EQ(parse("# header\n\na 1 2 3  # tip\n").size(), 1u);
  EXPECT_EQ(error_message([&] { parse("a 1 2\n"); }), "sites.txt: line 1: 3 fields, expected `name x y z` (metres)");
  EXPECT_EQ(error_message([&] { parse("a 1 2 3\nb 1 y 3\n"); }), "sites.txt: line 2, field 3 (y of `b`): `y` is not a number");
  EXPECT_EQ(error_message([&] { parse("a 1 2 nan\n"); }), "sites.txt: line 1, field 4 (z of `a`): `nan` is not a number");
  EXPECT_EQ(error_message([&] { parse("a 1 2 3\na 4 5 6\n"); }), "sites.txt: line 2: marker `a` has a site already");
}

TEST(MarkerOperator, InterpolatesTheElementAndRefusesSitesOffTheBody) {
  const FemModel model = test::spring_model(test::cube_mesh(false));
  // u = (z, 0, 0): linear, zero on the clamped face z = 0, so tet4 interpolation is exact
  Eigen::VectorXd x = Eigen::VectorXd::Zero(model.n());
  for (int f = 0; f < model.n(); ++f) {
    const int g = model.global_of_free[static_cast<std::size_t>(f)];
    if (g % 3 == 0) x[f] = model.mesh.nodes(2, g / 3);
  }
  const std::vector<MarkerSite> sites{{"a", {0.5, 0.5, 1.0}}, {"b", {0.2, 0.7, 0.4}}};
  const SparseMatrix T = marker_operator(model, sites, 0.01);
  ASSERT_EQ(T.rows(), 6);
  const Eigen::VectorXd p = T * x;
  EXPECT_NEAR(p[0], 1.0, 1e-12);
  EXPECT_NEAR(p[3], 0.4, 1e-12);
  EXPECT_NEAR(p.norm(), std::hypot(1.0, 0.4), 1e-12);
  const std::string e = error_message([&] { marker_operator(model, {{"far", {5, 5, 5}}}, 0.01); });
  EXPECT_EQ(e.substr(0, e.find(" (")), "marker `far`: its site is not on the body within 0.01 m");
}
