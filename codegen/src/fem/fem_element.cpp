// Element matrices of the linear FEM (MATH.md §1): isoparametric tet4/tet10 with isotropic linear
// elasticity and consistent mass, integrated by quadrature with a Jacobian per quadrature point.
#include <Eigen/LU>
#include <sstream>
#include <string>

#include "fem_detail.hpp"
#include "proprio/codegen/error.hpp"

namespace proprio::codegen::fem_detail {
namespace {

/// All permutations of the barycentric pattern (a, a, a, 1 - 3a): 4 points.
void add_orbit_4(TetRule& rule, double a, double w) {
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector4d L = Eigen::Vector4d::Constant(a);
    L[k] = 1.0 - 3.0 * a;
    rule.push_back({L, w});
  }
}

/// All permutations of the barycentric pattern (b, b, 1/2 - b, 1/2 - b): 6 points.
void add_orbit_6(TetRule& rule, double b, double w) {
  for (const auto& edge : kTetEdges) {
    Eigen::Vector4d L = Eigen::Vector4d::Constant(0.5 - b);
    L[edge[0]] = b;
    L[edge[1]] = b;
    rule.push_back({L, w});
  }
}

/// All permutations of the triangle pattern (a, a, 1 - 2a): 3 points.
void add_orbit_3(TriRule& rule, double a, double w) {
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d L = Eigen::Vector3d::Constant(a);
    L[k] = 1.0 - 2.0 * a;
    rule.push_back({L, w});
  }
}

}  // namespace

const TetRule& tet_rule_degree2() {
  // a = (5 - sqrt 5) / 20, equal weights; degree 2.
  static const TetRule rule = [] {
    TetRule r;
    add_orbit_4(r, 0.1381966011250105151795413, 1.0 / 24.0);
    return r;
  }();
  return rule;
}

const TetRule& tet_rule_degree5() {
  // Walkington's 14-point rule (degree 5, all weights positive), weights scaled to volume 1/6.
  static const TetRule rule = [] {
    TetRule r;
    add_orbit_4(r, 0.0927352503108912264023239, 0.01224884051939365826220737);
    add_orbit_4(r, 0.3108859192633006097581474, 0.01878132095300264180351627);
    add_orbit_6(r, 0.4544962958743503884398493, 0.007091003462846911705723646);
    return r;
  }();
  return rule;
}

const TriRule& tri_rule_degree4() {
  // Dunavant's 6-point rule (degree 4), weights scaled to area 1/2.
  static const TriRule rule = [] {
    TriRule r;
    add_orbit_3(r, 0.445948490915965, 0.5 * 0.223381589678011);
    add_orbit_3(r, 0.091576213509771, 0.5 * 0.109951743655322);
    return r;
  }();
  return rule;
}

void tet_shape(ElementType type, const Eigen::Vector4d& L, Eigen::VectorXd& N, Eigen::MatrixX3d& dN) {
  // d L_i / d(xi, eta, zeta): L0 = 1 - xi - eta - zeta, L1 = xi, L2 = eta, L3 = zeta.
  static const Eigen::Matrix<double, 4, 3> dL =
      (Eigen::Matrix<double, 4, 3>() << -1, -1, -1, 1, 0, 0, 0, 1, 0, 0, 0, 1).finished();
  if (type == ElementType::tet4) {
    N = L;
    dN = dL;
    return;
  }
  N.resize(10);
  dN.resize(10, 3);
  for (int i = 0; i < 4; ++i) {
    N[i] = L[i] * (2.0 * L[i] - 1.0);
    dN.row(i) = (4.0 * L[i] - 1.0) * dL.row(i);
  }
  for (int k = 0; k < 6; ++k) {
    const int i = kTetEdges[k][0], j = kTetEdges[k][1];
    N[4 + k] = 4.0 * L[i] * L[j];
    dN.row(4 + k) = 4.0 * (L[i] * dL.row(j) + L[j] * dL.row(i));
  }
}

void tri_shape(int nodes_per_face, const Eigen::Vector3d& L, Eigen::VectorXd& N, Eigen::MatrixX2d& dN) {
  static const Eigen::Matrix<double, 3, 2> dL = (Eigen::Matrix<double, 3, 2>() << -1, -1, 1, 0, 0, 1).finished();
  if (nodes_per_face == 3) {
    N = L;
    dN = dL;
    return;
  }
  N.resize(6);
  dN.resize(6, 2);
  for (int i = 0; i < 3; ++i) {
    N[i] = L[i] * (2.0 * L[i] - 1.0);
    dN.row(i) = (4.0 * L[i] - 1.0) * dL.row(i);
  }
  for (int k = 0; k < 3; ++k) {
    const int i = kTriEdges[k][0], j = kTriEdges[k][1];
    N[3 + k] = 4.0 * L[i] * L[j];
    dN.row(3 + k) = 4.0 * (L[i] * dL.row(j) + L[j] * dL.row(i));
  }
}

Lame lame(const Material& material) {
  const double E = material.youngs_modulus, nu = material.poisson_ratio;
  return {E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), E / (2.0 * (1.0 + nu))};
}

void element_matrices(const Mesh& mesh, int e, const Lame& lame, double density, Eigen::MatrixXd& Ke,
                      Eigen::MatrixXd& Me) {
  const int k = mesh.nodes_per_element();
  Eigen::Matrix3Xd X(3, k);  // element node coordinates
  for (int a = 0; a < k; ++a) X.col(a) = mesh.nodes.col(mesh.elements(a, e));
  Ke.setZero(3 * k, 3 * k);
  Me.setZero(3 * k, 3 * k);
  Eigen::VectorXd N;
  Eigen::MatrixX3d dN;
  Eigen::MatrixX3d G(k, 3);  // dN/dx, one row per node
  const auto jacobian = [&](const Eigen::Vector4d& L) {
    tet_shape(mesh.element, L, N, dN);
    const Eigen::Matrix3d J = X * dN;  // J_ij = d x_i / d xi_j
    const double det = J.determinant();
    if (!(det > 0.0)) {
      std::ostringstream msg;
      msg << "element " << e << " has a non-positive Jacobian determinant (" << det
          << " m^3) at a quadrature point: it is inverted or too curved";
      throw ModelError(msg.str());
    }
    return std::pair{J, det};
  };

  // Stiffness: K_ab(i, j) = integral of lambda g_a,i g_b,j + mu g_a,j g_b,i + mu (g_a . g_b) delta_ij,
  // g_a = grad N_a (the isotropic form of B^T D B). tet4: constant strain, one point suffices.
  // Straight tet10: B is linear, the 4-point degree-2 rule is exact. Curved tet10 (mid-nodes off
  // their edges, as gmsh puts them on a curved boundary): det J grad N_a = cof(J) grad_xi N_a is
  // cubic, and the constant-strain patch test holds only if it is integrated exactly, so those
  // elements use the degree-5 rule.
  static const TetRule centroid_rule{{Eigen::Vector4d::Constant(0.25), 1.0 / 6.0}};
  bool curved = false;
  if (mesh.element == ElementType::tet10)
    for (int m = 0; m < 6 && !curved; ++m) {
      const Eigen::Vector3d a = X.col(kTetEdges[m][0]), b = X.col(kTetEdges[m][1]);
      curved = (X.col(4 + m) - 0.5 * (a + b)).norm() > 1e-10 * (b - a).norm();
    }
  const TetRule& stiffness_rule = mesh.element == ElementType::tet4 ? centroid_rule
                                  : curved                          ? tet_rule_degree5()
                                                                    : tet_rule_degree2();
  for (const auto& qp : stiffness_rule) {
    const double w = qp.weight;
    const auto [J, det] = jacobian(qp.barycentric);
    G = dN * J.inverse();  // rows: (dN_a/dxi) J^{-1} = (grad N_a)^T
    const double wd = w * det;
    // Upper blocks only, mirrored below: K comes out symmetric to the bit (the Matrix Market
    // export stores it as symmetric), at half the cost.
    for (int b = 0; b < k; ++b) {
      for (int a = 0; a <= b; ++a) {
        const Eigen::RowVector3d ga = G.row(a), gb = G.row(b);
        const Eigen::Matrix3d P = ga.transpose() * gb;  // P_ij = g_a,i g_b,j; symmetric when a == b
        Eigen::Matrix3d block = lame.lambda * P + lame.mu * P.transpose();
        block.diagonal().array() += lame.mu * ga.dot(gb);
        Ke.block<3, 3>(3 * a, 3 * b) += wd * block;
      }
    }
  }
  for (int b = 0; b < k; ++b)
    for (int a = 0; a < b; ++a) Ke.block<3, 3>(3 * b, 3 * a) = Ke.block<3, 3>(3 * a, 3 * b).transpose();

  // Consistent mass: rho integral of N_a N_b, the same for each component (degree 4 for tet10).
  Eigen::MatrixXd scalar_mass = Eigen::MatrixXd::Zero(k, k);
  for (const auto& qp : tet_rule_degree5()) {
    const auto [J, det] = jacobian(qp.barycentric);
    scalar_mass.noalias() += (qp.weight * det * density) * (N * N.transpose());
  }
  scalar_mass.triangularView<Eigen::StrictlyLower>() = scalar_mass.transpose();  // symmetric to the bit
  for (int b = 0; b < k; ++b)
    for (int a = 0; a < k; ++a) Me.block<3, 3>(3 * a, 3 * b).diagonal().setConstant(scalar_mass(a, b));
}

}  // namespace proprio::codegen::fem_detail
