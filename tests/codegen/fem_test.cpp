// Linear FEM (MATH.md §1): element matrices, assembly with clamping, A_e / B_p loads and point
// interpolation, against closed forms (Euler-Bernoulli cantilever, patch test, rigid modes, exact
// integrals of polynomial fields).
#include <gtest/gtest.h>

#include <Eigen/CholmodSupport>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/modes.hpp"
#include "proprio/codegen/robot.hpp"
#include "support/box_mesh.hpp"

namespace {

using proprio::codegen::ElementType;
using proprio::codegen::FemModel;
using proprio::codegen::Material;
using proprio::codegen::Mesh;
using proprio::codegen::ModelError;
using proprio::codegen::Region;
using proprio::codegen::RobotSpec;
using proprio::codegen::SparseMatrix;
using proprio::test::box_mesh;
using proprio::test::BoxMeshOptions;
using Eigen::Vector3d;
using Eigen::Vector3i;
using Eigen::VectorXd;

using Cholesky = Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>;

Material silicone(double nu = 0.3) {
  Material m;
  m.youngs_modulus = 1.0e5;
  m.poisson_ratio = nu;
  m.density = 1070.0;
  m.rayleigh_mass = 0.5;
  m.rayleigh_stiffness = 0.002;
  return m;
}

Region plane(const Vector3d& point, const Vector3d& normal) {
  Region r;
  r.kind = Region::Kind::plane;
  r.point = point;
  r.normal = normal.normalized();
  return r;
}

Region box_region(const Vector3d& min, const Vector3d& max) {
  Region r;
  r.kind = Region::Kind::box;
  r.min = min;
  r.max = max;
  return r;
}

Region group(const std::string& name) {
  Region r;
  r.kind = Region::Kind::group;
  r.group = name;
  return r;
}

/// A robot clamped on the plane z = 0 (or the given region), without loads.
RobotSpec robot(const Material& material, const Region& fixed = plane(Vector3d::Zero(), Vector3d::UnitZ())) {
  RobotSpec r;
  r.name = "test";
  r.material = material;
  r.fixed = {fixed};
  return r;
}

/// Nodal vector (3 N) of a displacement field.
template <class Field>
VectorXd nodal(const Mesh& mesh, Field field) {
  VectorXd u(3 * mesh.node_count());
  for (int i = 0; i < mesh.node_count(); ++i) u.segment<3>(3 * i) = field(Vector3d(mesh.nodes.col(i)));
  return u;
}

/// Restriction of a global nodal vector to the free dofs of a model.
VectorXd free_part(const FemModel& model, const VectorXd& global) {
  VectorXd u(model.n());
  for (int i = 0; i < model.n(); ++i) u[i] = global[model.global_of_free[static_cast<std::size_t>(i)]];
  return u;
}

/// Per-axis resultant of each column of an n x k load matrix.
Eigen::Matrix3Xd resultants(const FemModel& model, const SparseMatrix& B) {
  Eigen::Matrix3Xd out = Eigen::Matrix3Xd::Zero(3, B.cols());
  for (int j = 0; j < B.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(B, j); it; ++it)
      out(model.global_of_free[static_cast<std::size_t>(it.row())] % 3, j) += it.value();
  return out;
}

double symmetry_error(const SparseMatrix& A) {
  const SparseMatrix At = A.transpose();
  return (A - At).norm() / A.norm();
}

const Vector3d kBox(0.02, 0.015, 0.03);

// ---- element integrals ------------------------------------------------------------------------

// The tet10 consistent mass needs a degree-4 rule: the quadratic field u_x = x^2 must give
// u^T M u = rho integral of x^4 dV = rho b c a^5 / 5 exactly (a 4-point rule gets this wrong).
TEST(FemElement, Tet10MassIntegratesQuarticExactly) {
  BoxMeshOptions options;
  options.vertex_jitter = 0.25;  // irregular, still straight-sided
  const Mesh mesh = box_mesh(kBox, Vector3i(3, 2, 4), ElementType::tet10, options);
  const auto m = proprio::codegen::assemble_unclamped(mesh, silicone());
  const VectorXd u = nodal(mesh, [](const Vector3d& x) { return Vector3d(x[0] * x[0], 0, 0); });
  const double a = kBox[0], b = kBox[1], c = kBox[2];
  const double expected = 1070.0 * b * c * std::pow(a, 5) / 5.0;
  EXPECT_NEAR(u.dot(m.M * u), expected, 1e-12 * expected);
}

TEST(FemElement, Tet4MassIntegratesQuadraticExactly) {
  BoxMeshOptions options;
  options.vertex_jitter = 0.25;
  const Mesh mesh = box_mesh(kBox, Vector3i(3, 2, 4), ElementType::tet4, options);
  const auto m = proprio::codegen::assemble_unclamped(mesh, silicone());
  const VectorXd u = nodal(mesh, [](const Vector3d& x) { return Vector3d(0, x[0], 0); });
  const double a = kBox[0], b = kBox[1], c = kBox[2];
  const double expected = 1070.0 * b * c * std::pow(a, 3) / 3.0;
  EXPECT_NEAR(u.dot(m.M * u), expected, 1e-12 * expected);
}

// Strain energy of u = (x^2, 0, 0): eps_xx = 2x, so u^T K u = (lambda + 2 mu) 4 integral x^2 dV.
TEST(FemElement, Tet10StiffnessIntegratesQuadraticFieldExactly) {
  BoxMeshOptions options;
  options.vertex_jitter = 0.25;
  const Mesh mesh = box_mesh(kBox, Vector3i(3, 2, 4), ElementType::tet10, options);
  const Material mat = silicone(0.3);
  const auto m = proprio::codegen::assemble_unclamped(mesh, mat);
  const VectorXd u = nodal(mesh, [](const Vector3d& x) { return Vector3d(x[0] * x[0], 0, 0); });
  const double E = mat.youngs_modulus, nu = mat.poisson_ratio;
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  const double a = kBox[0], b = kBox[1], c = kBox[2];
  const double expected = (lambda + 2 * mu) * 4.0 * std::pow(a, 3) / 3.0 * b * c;
  EXPECT_NEAR(u.dot(m.K * u), expected, 1e-10 * expected);
}

// ---- unclamped matrices -----------------------------------------------------------------------

class FemBothElements : public ::testing::TestWithParam<ElementType> {};

// Total mass: u^T M u = rho V for each unit translation, also with curved tet10 and a cavity.
TEST_P(FemBothElements, TotalMassIsRhoV) {
  BoxMeshOptions options;
  options.vertex_jitter = 0.2;
  options.mid_jitter = 0.1;
  options.solid = [](int i, int j, int k) { return !(i == 1 && j == 1 && k == 2); };  // one-cell cavity
  const Vector3i cells(3, 3, 4);
  const Mesh mesh = box_mesh(kBox, cells, GetParam(), options);
  const auto m = proprio::codegen::assemble_unclamped(mesh, silicone());
  const double volume = kBox.prod() * (1.0 - 1.0 / cells.prod());
  for (int c = 0; c < 3; ++c) {
    const VectorXd u = nodal(mesh, [c](const Vector3d&) { return Vector3d(Vector3d::Unit(c)); });
    EXPECT_NEAR(u.dot(m.M * u), 1070.0 * volume, 1e-12 * 1070.0 * volume) << "axis " << c;
  }
  EXPECT_EQ(symmetry_error(m.M), 0.0);
  EXPECT_EQ(symmetry_error(m.K), 0.0);
}

// Unclamped K has exactly the 6 rigid-body modes as null space: K r = 0 for the three
// translations and three rotations, and the 7th eigenvalue is well away from zero.
TEST_P(FemBothElements, SixRigidBodyZeroModes) {
  BoxMeshOptions options;
  options.vertex_jitter = 0.2;
  const Vector3i cells = GetParam() == ElementType::tet4 ? Vector3i(2, 2, 2) : Vector3i(1, 1, 2);
  const Mesh mesh = box_mesh(kBox, cells, GetParam(), options);
  const auto m = proprio::codegen::assemble_unclamped(mesh, silicone());
  const Eigen::MatrixXd K(m.K);
  const double scale = K.norm();
  for (int c = 0; c < 3; ++c) {
    const VectorXd translation = nodal(mesh, [c](const Vector3d&) { return Vector3d(Vector3d::Unit(c)); });
    const VectorXd rotation = nodal(mesh, [c](const Vector3d& x) { return Vector3d(Vector3d::Unit(c).cross(x)); });
    EXPECT_LT((K * translation).norm(), 1e-12 * scale * translation.norm()) << "translation " << c;
    EXPECT_LT((K * rotation).norm(), 1e-12 * scale * rotation.norm()) << "rotation " << c;
  }
  const VectorXd lambda = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(K, Eigen::EigenvaluesOnly).eigenvalues();
  const double top = lambda.maxCoeff();
  for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(lambda[i]), 1e-12 * top) << "eigenvalue " << i;
  EXPECT_GT(lambda[6], 1e-4 * top) << "a seventh (spurious) zero mode";
}

// Constant-strain patch test: with a linear field imposed on the boundary nodes, solving for the
// interior nodes must give the linear field exactly (irregular mesh; curved tet10 elements too,
// which the isoparametric map still passes).
TEST_P(FemBothElements, ConstantStrainPatchTest) {
  BoxMeshOptions options;
  options.vertex_jitter = 0.25;
  options.mid_jitter = 0.1;
  const Mesh mesh = box_mesh(kBox, Vector3i(3, 3, 3), GetParam(), options);
  const auto m = proprio::codegen::assemble_unclamped(mesh, silicone(0.3));
  Eigen::Matrix3d G;
  G << 1e-3, 2e-3, -1e-3, 0.5e-3, -2e-3, 1.5e-3, 3e-3, 1e-3, 0.2e-3;
  const Vector3d a(1e-4, -2e-4, 3e-4);
  const VectorXd exact = nodal(mesh, [&](const Vector3d& x) { return Vector3d(a + G * x); });

  std::vector<bool> boundary(static_cast<std::size_t>(mesh.node_count()), false);
  for (int f = 0; f < mesh.boundary.cols(); ++f)
    for (int k = 0; k < mesh.boundary.rows(); ++k) boundary[static_cast<std::size_t>(mesh.boundary(k, f))] = true;
  std::vector<int> interior;  // interior dofs
  for (int i = 0; i < mesh.node_count(); ++i)
    if (!boundary[static_cast<std::size_t>(i)])
      for (int c = 0; c < 3; ++c) interior.push_back(3 * i + c);
  ASSERT_GT(interior.size(), 10u);
  // S selects the interior dofs; K_ii u_i = -K_ib u_b = -(S K (u_exact with interior zeroed)).
  SparseMatrix S(static_cast<Eigen::Index>(interior.size()), 3 * mesh.node_count());
  for (std::size_t r = 0; r < interior.size(); ++r) S.insert(static_cast<Eigen::Index>(r), interior[r]) = 1.0;
  VectorXd boundary_values = exact;
  for (int dof : interior) boundary_values[dof] = 0.0;
  const SparseMatrix Kii = S * m.K * SparseMatrix(S.transpose());
  Cholesky solver(Kii);
  ASSERT_EQ(solver.info(), Eigen::Success);
  const VectorXd ui = solver.solve(VectorXd(-(S * (m.K * boundary_values))));
  const VectorXd expected = S * exact;
  EXPECT_LT((ui - expected).cwiseAbs().maxCoeff(), 1e-10 * expected.cwiseAbs().maxCoeff());
}

// ---- clamped model ----------------------------------------------------------------------------

TEST_P(FemBothElements, ClampedMatricesAreSymmetricPositiveDefinite) {
  BoxMeshOptions options;
  options.vertex_jitter = 0.2;
  const Mesh mesh = box_mesh(kBox, Vector3i(2, 2, 4), GetParam(), options);
  const FemModel model = proprio::codegen::assemble(robot(silicone()), mesh);
  // Clamped: the 3 x 3 (tet4) or 5 x 5 (tet10) nodes of the face z = 0.
  const int face_nodes = GetParam() == ElementType::tet4 ? 9 : 25;
  ASSERT_EQ(static_cast<int>(model.clamped_nodes.size()), face_nodes);
  EXPECT_EQ(model.n(), 3 * (mesh.node_count() - face_nodes));
  for (int node : model.clamped_nodes) EXPECT_NEAR(mesh.nodes(2, node), 0.0, 1e-15);
  for (int i = 0; i < model.n(); ++i)
    EXPECT_EQ(model.free_of_global[static_cast<std::size_t>(model.global_of_free[static_cast<std::size_t>(i)])], i);
  EXPECT_EQ(model.K.rows(), model.n());
  // Symmetric to the bit (the Matrix Market export relies on it).
  EXPECT_EQ(symmetry_error(model.K), 0.0);
  EXPECT_EQ(symmetry_error(model.M), 0.0);
  Cholesky K(model.K), M(model.M);
  EXPECT_EQ(K.info(), Eigen::Success);
  EXPECT_EQ(M.info(), Eigen::Success);
  const SparseMatrix C = model.C();
  EXPECT_NEAR((C - 0.5 * model.M - 0.002 * model.K).norm(), 0.0, 1e-14 * C.norm());
}

INSTANTIATE_TEST_SUITE_P(Elements, FemBothElements, ::testing::Values(ElementType::tet4, ElementType::tet10),
                         [](const auto& info) { return info.param == ElementType::tet4 ? "tet4" : "tet10"; });

// ---- loads ------------------------------------------------------------------------------------

TEST_P(FemBothElements, ContactResultantEqualsForceAndActsAtFaceCentroid) {
  BoxMeshOptions options;
  options.vertex_jitter = 0.2;
  const Mesh mesh = box_mesh(kBox, Vector3i(3, 2, 4), GetParam(), options);
  RobotSpec r = robot(silicone());
  r.contacts.push_back({"tip", plane(Vector3d(0, 0, kBox[2]), Vector3d::UnitZ())});
  r.contacts.push_back({"side", group("x1")});
  const FemModel model = proprio::codegen::assemble(r, mesh);
  ASSERT_EQ(model.contacts.size(), 2u);
  const auto& tip = model.contacts[static_cast<std::size_t>(model.contact_index("tip"))];
  ASSERT_EQ(tip.A_e.rows(), model.n());
  ASSERT_EQ(tip.A_e.cols(), 3);
  EXPECT_LT((resultants(model, tip.A_e) - Eigen::Matrix3d::Identity()).norm(), 1e-13);
  // A uniform traction's nodal loads have their first moment at the face centroid (x is in the
  // span of the surface shape functions): area-weighted, not an equal split.
  Vector3d moment = Vector3d::Zero();
  for (SparseMatrix::InnerIterator it(tip.A_e, 0); it; ++it) {
    const int g = model.global_of_free[static_cast<std::size_t>(it.row())];
    moment += it.value() * mesh.nodes.col(g / 3);
  }
  EXPECT_LT((moment - Vector3d(kBox[0] / 2, kBox[1] / 2, kBox[2])).norm(), 1e-14);
  // The side face touches the clamp at z = 0: those loads go to the support, the rest stay.
  const Eigen::Matrix3Xd side = resultants(model, model.contacts[1].A_e);
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(side(c, c), 0.5);
    EXPECT_LT(side(c, c), 1.0);
  }
}

// A region that selects nodes but no whole face: equal split over its nodes.
TEST(FemLoads, ContactOnSingleNodeSplitsEqually) {
  const Mesh mesh = box_mesh(kBox, Vector3i(2, 2, 2), ElementType::tet4);
  RobotSpec r = robot(silicone());
  const Vector3d corner = kBox;
  r.contacts.push_back({"corner", box_region(corner - Vector3d::Constant(1e-6), corner + Vector3d::Constant(1e-6))});
  const FemModel model = proprio::codegen::assemble(r, mesh);
  const auto& A = model.contacts[0].A_e;
  ASSERT_EQ(model.contacts[0].nodes.size(), 1u);
  EXPECT_EQ(A.nonZeros(), 3);
  EXPECT_LT((resultants(model, A) - Eigen::Matrix3d::Identity()).norm(), 1e-15);
}

// Unit pressure on one flat outer face (x = a, outward normal +x) pushes into the material:
// resultant -area e_x.
TEST_P(FemBothElements, PressureOnFlatFaceGivesAreaTimesNormal) {
  BoxMeshOptions options;
  options.vertex_jitter = 0.2;
  const Mesh mesh = box_mesh(kBox, Vector3i(2, 3, 4), GetParam(), options);
  RobotSpec r = robot(silicone(), plane(Vector3d::Zero(), Vector3d::UnitX()));  // clamp x = 0
  r.actuation.push_back({"face", group("x1")});
  const FemModel model = proprio::codegen::assemble(r, mesh);
  ASSERT_EQ(model.p(), 1);
  ASSERT_EQ(model.B_p.rows(), model.n());
  const double area = kBox[1] * kBox[2];
  EXPECT_LT((resultants(model, model.B_p).col(0) - Vector3d(-area, 0, 0)).norm(), 1e-13 * area);
}

// Closed cavity: the resultant of the pressure load vanishes, and its virtual work on the
// position field x is integral of x . n_in dA = 3 V_cavity (divergence theorem), which fixes the
// sign convention (pressure inflates) and the consistent weighting at the same time.
TEST_P(FemBothElements, PressureOnClosedCavity) {
  BoxMeshOptions options;
  options.vertex_jitter = 0.2;
  options.solid = [](int i, int j, int k) { return !(i >= 1 && i <= 2 && j >= 1 && j <= 2 && k >= 1 && k <= 2); };
  const Vector3i cells(4, 4, 4);
  const Mesh mesh = box_mesh(kBox, cells, GetParam(), options);
  RobotSpec r = robot(silicone());
  r.actuation.push_back({"cavity", group("cavity")});
  r.contacts.push_back({"tip", plane(Vector3d(0, 0, kBox[2]), Vector3d::UnitZ())});
  const FemModel model = proprio::codegen::assemble(r, mesh);
  EXPECT_EQ(model.chamber_index("cavity"), 0);
  const Vector3d h = kBox.cwiseQuotient(cells.cast<double>());
  const double cavity_area = 2 * (4 * h[0] * h[1] + 4 * h[1] * h[2] + 4 * h[0] * h[2]);
  const double cavity_volume = 8 * h.prod();
  EXPECT_LT(resultants(model, model.B_p).col(0).norm(), 1e-13 * cavity_area);
  const VectorXd x = free_part(model, nodal(mesh, [](const Vector3d& y) { return y; }));
  EXPECT_NEAR(model.B_p.col(0).dot(x), 3.0 * cavity_volume, 1e-12 * cavity_volume);
  // B_u = [A_e, B_p] of the tip case.
  const SparseMatrix B = model.input_matrix(0);
  ASSERT_EQ(B.cols(), 4);
  Eigen::MatrixXd expected(model.n(), 4);
  expected << Eigen::MatrixXd(model.contacts[0].A_e), Eigen::MatrixXd(model.B_p);
  EXPECT_EQ((Eigen::MatrixXd(B) - expected).norm(), 0.0);
}

// ---- point interpolation ----------------------------------------------------------------------

// The interpolation reproduces every field in the element's span: linear (tet4), quadratic
// (straight tet10), and the isoparametric map itself on curved tet10 (nodal coordinates
// interpolate to the point: the inverse map is right).
TEST_P(FemBothElements, PointInterpolationReproducesFieldsInTheSpan) {
  const bool quadratic = GetParam() == ElementType::tet10;
  for (const double mid_jitter : {0.0, 0.08}) {
    if (!quadratic && mid_jitter > 0) continue;
    BoxMeshOptions options;
    options.vertex_jitter = 0.15;
    options.mid_jitter = mid_jitter;
    const Mesh mesh = box_mesh(kBox, Vector3i(3, 3, 6), GetParam(), options);
    const FemModel model = proprio::codegen::assemble(robot(silicone()), mesh);
    const auto field = [&](const Vector3d& x) -> Vector3d {
      const Vector3d linear(1 + 2 * x[0] - x[1], 3 * x[2] + x[0], -x[1] + 0.5 * x[2]);
      if (!quadratic) return linear;
      return linear + Vector3d(x[0] * x[1], x[2] * x[2], x[0] * x[0] - x[1] * x[2]) * 100.0;
    };
    const VectorXd u = free_part(model, nodal(mesh, field));
    const VectorXd positions = free_part(model, nodal(mesh, [](const Vector3d& x) { return x; }));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int trial = 0; trial < 30; ++trial) {
      // Away from the clamp (z > 2 cells), so the element has no clamped node.
      const Vector3d p(kBox[0] * unit(rng), kBox[1] * unit(rng), kBox[2] * (0.34 + 0.66 * unit(rng)));
      const SparseMatrix P = proprio::codegen::point_interpolation(model, p);
      ASSERT_EQ(P.rows(), 3);
      ASSERT_EQ(P.cols(), model.n());
      EXPECT_LT((P * positions - p).norm(), 1e-12 * kBox.norm()) << "trial " << trial;
      if (mid_jitter == 0.0) {
        EXPECT_LT((P * u - field(p)).norm(), 1e-11) << "trial " << trial;
      }
    }
  }
}

TEST(FemLocate, PointOutsideIsAnErrorAndSlightlyOutsideSnapsToTheSurface) {
  const Mesh mesh = box_mesh(kBox, Vector3i(2, 2, 4), ElementType::tet10);
  const FemModel model = proprio::codegen::assemble(robot(silicone()), mesh);
  const VectorXd positions = free_part(model, nodal(mesh, [](const Vector3d& x) { return x; }));
  // Slightly outside the face x = a: evaluated at the nearest surface point.
  const Vector3d near(kBox[0] + 1e-4, 0.4 * kBox[1], 0.7 * kBox[2]);
  const SparseMatrix P = proprio::codegen::point_interpolation(model, near);
  EXPECT_LT((P * positions - Vector3d(kBox[0], near[1], near[2])).norm(), 1e-12);
  // Outside the tolerance.
  try {
    proprio::codegen::point_interpolation(model, near, 1e-5);
    FAIL() << "expected ModelError";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("outside the mesh"), std::string::npos) << e.what();
  }
  EXPECT_THROW(proprio::codegen::point_interpolation(model, Vector3d(0.1, 0.0, 0.0)), ModelError);
  EXPECT_THROW(proprio::codegen::point_interpolation(model, Vector3d(NAN, 0.0, 0.0)), ModelError);
}

// ---- bad input --------------------------------------------------------------------------------

std::string model_error(const RobotSpec& r, const Mesh& mesh) {
  try {
    proprio::codegen::assemble(r, mesh);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "no error";
}

TEST(FemBadInput, NoClampedNode) {
  const Mesh mesh = box_mesh(kBox, Vector3i(1, 1, 2), ElementType::tet4);
  const std::string msg = model_error(robot(silicone(), plane(Vector3d(0, 0, -1), Vector3d::UnitZ())), mesh);
  EXPECT_NE(msg.find("no clamped node"), std::string::npos) << msg;
  EXPECT_NE(msg.find("free-floating"), std::string::npos) << msg;
  RobotSpec none = robot(silicone());
  none.fixed.clear();
  EXPECT_NE(model_error(none, mesh).find("no clamped node"), std::string::npos);
}

TEST(FemBadInput, ClampOnALineLeavesARotationFree) {
  const Mesh mesh = box_mesh(kBox, Vector3i(1, 1, 2), ElementType::tet4);
  const Region edge = box_region(Vector3d(-1e-6, -1e-6, -1), Vector3d(1e-6, 1e-6, 1));  // the z edge
  const std::string msg = model_error(robot(silicone(), edge), mesh);
  EXPECT_NE(msg.find("collinear"), std::string::npos) << msg;
}

TEST(FemBadInput, ContactRegionSelectingNothingNamesTheContact) {
  const Mesh mesh = box_mesh(kBox, Vector3i(1, 1, 2), ElementType::tet4);
  RobotSpec r = robot(silicone());
  r.contacts.push_back({"nowhere", plane(Vector3d(0, 0, 5), Vector3d::UnitZ())});
  const std::string msg = model_error(r, mesh);
  EXPECT_NE(msg.find("contact 'nowhere'"), std::string::npos) << msg;
}

TEST(FemBadInput, ContactOnlyOnClampedNodesAndBrokenMeshes) {
  const Mesh mesh = box_mesh(kBox, Vector3i(1, 1, 2), ElementType::tet4);
  RobotSpec r = robot(silicone());
  r.contacts.push_back({"base", plane(Vector3d::Zero(), Vector3d::UnitZ())});
  std::string msg = model_error(r, mesh);
  EXPECT_NE(msg.find("contact 'base'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("clamped"), std::string::npos) << msg;

  Mesh orphan = mesh;  // a node no element uses
  orphan.nodes.conservativeResize(3, orphan.nodes.cols() + 1);
  orphan.nodes.col(orphan.nodes.cols() - 1) = Vector3d(1, 1, 1);
  msg = model_error(robot(silicone()), orphan);
  EXPECT_NE(msg.find("belongs to no element"), std::string::npos) << msg;

  Mesh mixed = mesh;  // tet4 elements with tri6 faces
  mixed.boundary.conservativeResize(6, Eigen::NoChange);
  mixed.boundary.bottomRows(3).setZero();
  msg = model_error(robot(silicone()), mixed);
  EXPECT_NE(msg.find("tri3"), std::string::npos) << msg;

  Mesh inverted = mesh;
  std::swap(inverted.elements(1, 0), inverted.elements(2, 0));
  msg = model_error(robot(silicone()), inverted);
  EXPECT_NE(msg.find("element 0"), std::string::npos) << msg;
}

TEST(FemBadInput, UnknownNamesAndBadMaterial) {
  const Mesh mesh = box_mesh(kBox, Vector3i(1, 1, 2), ElementType::tet4);
  RobotSpec r = robot(silicone());
  r.contacts.push_back({"tip", plane(Vector3d(0, 0, kBox[2]), Vector3d::UnitZ())});
  const FemModel model = proprio::codegen::assemble(r, mesh);
  try {
    (void)model.contact_index("missing");
    FAIL() << "expected ModelError";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("'tip'"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)model.chamber_index("missing"), ModelError);
  EXPECT_THROW((void)model.input_matrix(1), ModelError);
  RobotSpec bad = robot(silicone(0.5));
  EXPECT_NE(model_error(bad, mesh).find("poisson_ratio"), std::string::npos);
  bad = robot(silicone());
  bad.material.youngs_modulus = 0.0;
  EXPECT_NE(model_error(bad, mesh).find("youngs_modulus"), std::string::npos);
  RobotSpec chamber = robot(silicone());
  chamber.actuation.push_back({"c0", group("chamber_0")});
  EXPECT_NE(model_error(chamber, mesh).find("chamber 'c0'"), std::string::npos);
}

// ---- cantilever against Euler-Bernoulli --------------------------------------------------------

struct CantileverResult {
  double deflection_error, frequency_error;
  int dof;
};

/// Square bar h x h x L along z, clamped at z = 0, unit tip force along x distributed over the
/// tip face. Relative errors of the tip deflection (at the tip face's centre) against
/// F L^3 / (3 E I) and of the first bending frequency against (1.8751^2 / 2 pi) sqrt(E I / (rho A L^4)).
CantileverResult cantilever(const Mesh& mesh, double h, double L, double nu) {
  const Material mat = silicone(nu);
  RobotSpec r = robot(mat);
  r.contacts.push_back({"tip", plane(Vector3d(0, 0, L), Vector3d::UnitZ())});
  const FemModel model = proprio::codegen::assemble(r, mesh);
  Cholesky K(model.K);
  EXPECT_EQ(K.info(), Eigen::Success);
  const double F = 1e-3;
  const VectorXd u = K.solve(VectorXd(model.contacts[0].A_e * Vector3d(F, 0, 0)));
  const double tip = (proprio::codegen::point_interpolation(model, Vector3d(h / 2, h / 2, L)) * u)[0];
  const double E = mat.youngs_modulus, I = std::pow(h, 4) / 12.0, A = h * h;
  const double beam = F * std::pow(L, 3) / (3 * E * I);
  const auto modes = proprio::codegen::lowest_modes(model.K, model.M, 2);
  const double f1 = modes.frequencies_hz()[0];
  const double beam_f1 = 1.8751 * 1.8751 / (2 * std::numbers::pi) * std::sqrt(E * I / (mat.density * A * std::pow(L, 4)));
  return {tip / beam - 1.0, f1 / beam_f1 - 1.0, model.n()};
}

TEST(FemCantilever, Tet10MatchesEulerBernoulliWithinTwoPercent) {
  const double h = 0.01, L = 0.2;  // L / h = 20: shear and clamp effects well under 1%
  const Mesh mesh = box_mesh(Vector3d(h, h, L), Vector3i(2, 2, 20), ElementType::tet10);
  const auto r = cantilever(mesh, h, L, 0.3);
  RecordProperty("dof", r.dof);
  std::printf("tet10 cantilever (%d dof): deflection error %+.3f%%, frequency error %+.3f%%\n", r.dof,
              100 * r.deflection_error, 100 * r.frequency_error);
  EXPECT_LT(std::abs(r.deflection_error), 0.02);
  EXPECT_LT(std::abs(r.frequency_error), 0.02);
}

// Linear tets lock in bending (MATH.md §1): too stiff, but converging under refinement.
TEST(FemCantilever, Tet4ConvergesUnderRefinement) {
  const double h = 0.01, L = 0.2;
  double previous_deflection = INFINITY, previous_frequency = INFINITY;
  for (int level = 1; level <= 4; level *= 2) {
    const Mesh mesh = box_mesh(Vector3d(h, h, L), Vector3i(level, level, 10 * level), ElementType::tet4);
    const auto r = cantilever(mesh, h, L, 0.3);
    std::printf("tet4 cantilever level %d (%d dof): deflection error %+.2f%%, frequency error %+.2f%%\n", level, r.dof,
                100 * r.deflection_error, 100 * r.frequency_error);
    EXPECT_LT(r.deflection_error, 0.0) << "locking makes tet4 too stiff";
    EXPECT_LT(std::abs(r.deflection_error), 0.9 * std::abs(previous_deflection)) << "level " << level;
    EXPECT_LT(std::abs(r.frequency_error), 0.9 * std::abs(previous_frequency)) << "level " << level;
    if (level == 4) {
      EXPECT_LT(std::abs(r.deflection_error), 0.4);
      EXPECT_LT(std::abs(r.frequency_error), 0.25);
    }
    previous_deflection = r.deflection_error;
    previous_frequency = r.frequency_error;
  }
}

// The same on a gmsh mesh of the thesis's bar (examples/robots/bar.yaml: cylinder L = 0.15 m,
// r = 0.005 m, L / d = 15, nu = 0.45), tet10 with curved boundary elements, tip force on the end
// face. Euler-Bernoulli with I = pi r^4 / 4; shear adds about 0.3% at this slenderness.
TEST(FemCantilever, GmshCylinderTet10MatchesEulerBernoulli) {
  RobotSpec r = proprio::codegen::load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/bar.yaml");
  const double L = r.geometry.length, radius = r.geometry.radius;
  r.mesh.element = ElementType::tet10;
  r.mesh.size = 0.003;
  r.contacts = {{"tip", plane(Vector3d(0, 0, L), Vector3d::UnitZ())}};
  const Mesh mesh = proprio::codegen::make_mesh(r);
  const FemModel model = proprio::codegen::assemble(r, mesh);
  Cholesky K(model.K);
  ASSERT_EQ(K.info(), Eigen::Success);
  EXPECT_LT((resultants(model, model.contacts[0].A_e) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  const double F = 1e-3, E = r.material.youngs_modulus, I = std::numbers::pi * std::pow(radius, 4) / 4;
  const double A = std::numbers::pi * radius * radius;
  const VectorXd u = K.solve(VectorXd(model.contacts[0].A_e * Vector3d(0, F, 0)));
  const double tip = (proprio::codegen::point_interpolation(model, Vector3d(0, 0, L)) * u)[1];
  const double deflection_error = tip / (F * std::pow(L, 3) / (3 * E * I)) - 1.0;
  const double f1 = proprio::codegen::lowest_modes(model.K, model.M, 2).frequencies_hz()[0];
  const double beam_f1 =
      1.8751 * 1.8751 / (2 * std::numbers::pi) * std::sqrt(E * I / (r.material.density * A * std::pow(L, 4)));
  const double frequency_error = f1 / beam_f1 - 1.0;
  std::printf("gmsh cylinder tet10 cantilever (%d dof): deflection error %+.3f%%, frequency error %+.3f%%\n", model.n(),
              100 * deflection_error, 100 * frequency_error);
  EXPECT_LT(std::abs(deflection_error), 0.02);
  EXPECT_LT(std::abs(frequency_error), 0.02);
}

// PneuNet chambers (examples/robots/pneunet.yaml): each chamber's cavity is closed, so the
// pressure resultant vanishes, and x^T B_p = 3 V_cavity > 0 (pressure inflates). Inflating the
// chambers above the strain-limiting base (-y side) bends the tip towards -y.
TEST(FemLoads, PneuNetChambersAreClosedAndBendTheActuator) {
  const RobotSpec r = proprio::codegen::load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/pneunet.yaml");
  const Mesh mesh = proprio::codegen::make_mesh(r);
  const FemModel model = proprio::codegen::assemble(r, mesh);
  ASSERT_EQ(model.p(), 2);
  ASSERT_EQ(model.contacts.size(), 1u);
  EXPECT_LT((resultants(model, model.contacts[0].A_e) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  const VectorXd x = free_part(model, nodal(mesh, [](const Vector3d& y) { return y; }));
  const Eigen::Matrix3Xd resultant = resultants(model, model.B_p);
  for (int c = 0; c < model.p(); ++c) {
    double area = 0.0;  // of the faceted (vertex) surface, close enough for a scale
    for (int f : model.chambers[static_cast<std::size_t>(c)].faces) {
      const Vector3d a = mesh.nodes.col(mesh.boundary(0, f)), b = mesh.nodes.col(mesh.boundary(1, f)),
                     d = mesh.nodes.col(mesh.boundary(2, f));
      area += 0.5 * (b - a).cross(d - a).norm();
    }
    EXPECT_GT(area, 0.0);
    EXPECT_LT(resultant.col(c).norm(), 1e-12 * area) << "chamber " << c;
    EXPECT_GT(model.B_p.col(c).dot(x), 0.0) << "chamber " << c;
  }
  Cholesky K(model.K);
  ASSERT_EQ(K.info(), Eigen::Success);
  const VectorXd u = K.solve(VectorXd(model.B_p * Eigen::Vector2d(1000.0, 1000.0)));
  const Vector3d tip_centre(r.geometry.pneunet.width / 2, r.geometry.pneunet.height / 2, r.geometry.pneunet.length);
  const Vector3d tip = proprio::codegen::point_interpolation(model, tip_centre) * u;
  EXPECT_LT(tip[1], 0.0) << "tip displacement " << tip.transpose();
  EXPECT_GT(std::abs(tip[1]), 10 * std::abs(tip[0]));
}

// The thesis's bar as shipped (examples/robots/bar.yaml): 10 surface-band contact segments along
// z. Each band's A_e carries the unit force on the bar's surface; the first band touches
// the clamp at z = 0, where part of the load goes straight into the support. The IMU sites lie on
// the true cylinder, which the curved tet10 boundary approximates: they interpolate within a
// fraction of the mesh size.
TEST(FemLoads, BarSegmentsAndImuSites) {
  const RobotSpec r = proprio::codegen::load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/bar.yaml");
  const Mesh mesh = proprio::codegen::make_mesh(r);
  const FemModel model = proprio::codegen::assemble(r, mesh);
  ASSERT_EQ(model.contacts.size(), 10u);
  for (std::size_t k = 0; k < model.contacts.size(); ++k) {
    const auto& group = model.contacts[k];
    const Eigen::Matrix3Xd resultant = resultants(model, group.A_e);
    if (k == 0) {
      EXPECT_GT(resultant.diagonal().minCoeff(), 0.5) << group.name;
      EXPECT_LE(resultant.diagonal().maxCoeff(), 1.0 + 1e-12) << group.name;
    } else {
      EXPECT_LT((resultant - Eigen::Matrix3d::Identity()).norm(), 1e-12) << group.name;
    }
    // Every loaded node lies on the surface within the band: the lateral surface, or the end caps
    // for the first and last band (a band holds every boundary node in its z range).
    const double lo = 0.015 * static_cast<double>(k), hi = lo + 0.015;
    for (int node : group.nodes) {
      const Vector3d x = mesh.nodes.col(node);
      const bool cap = std::abs(x[2]) < 1e-9 || std::abs(x[2] - r.geometry.length) < 1e-9;
      if (!cap) {
        EXPECT_NEAR(x.head<2>().norm(), r.geometry.radius, 1e-3 * r.geometry.radius) << group.name;
      }
      EXPECT_GE(x[2], lo - 1e-9);
      EXPECT_LE(x[2], hi + 1e-9);
    }
  }
  const VectorXd positions = free_part(model, nodal(mesh, [](const Vector3d& x) { return x; }));
  for (const auto& imu : r.sensors.imus) {
    const SparseMatrix P = proprio::codegen::point_interpolation(model, imu.at);
    EXPECT_LT((P * positions - imu.at).norm(), 0.05 * r.mesh.size) << imu.name;
  }
}

}  // namespace
