#pragma once
// Pieces of the linear FEM (MATH.md §1) shared by the fem*.cpp sources, private to them:
// shape functions of tet4/tet10 and tri3/tri6 in barycentric form (node orderings of mesh.hpp),
// quadrature rules, element stiffness and consistent mass, and the surface loads A_e and B_p.
#include <Eigen/Core>
#include <array>
#include <vector>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/robot.hpp"

namespace proprio::codegen::fem_detail {

/// Edge mid-nodes of the tet10 (mesh.hpp): node 4 + k sits on edge kTetEdges[k].
inline constexpr std::array<std::array<int, 2>, 6> kTetEdges{{{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}}};
/// Edge mid-nodes of the tri6 (mesh.hpp): node 3 + k sits on edge kTriEdges[k].
inline constexpr std::array<std::array<int, 2>, 3> kTriEdges{{{0, 1}, {1, 2}, {0, 2}}};

/// A quadrature point in barycentric coordinates and its weight; weights sum to the reference
/// measure (1/6 for the reference tet, 1/2 for the reference triangle), so that
/// integral f dV = sum w * f * det J with J = dx/d(xi, eta, zeta), xi = L1, eta = L2, zeta = L3.
template <int Dim>
struct QuadraturePoint {
  Eigen::Matrix<double, Dim + 1, 1> barycentric;
  double weight;
};
using TetRule = std::vector<QuadraturePoint<3>>;
using TriRule = std::vector<QuadraturePoint<2>>;

/// 4-point tet rule, exact for degree 2: the tet10 stiffness integrand B^T D B on a straight-sided
/// element (B linear) is integrated exactly.
const TetRule& tet_rule_degree2();
/// 14-point tet rule with positive weights, exact for degree 5: covers the tet10 consistent mass
/// integrand N^T N (degree 4).
const TetRule& tet_rule_degree5();
/// 6-point triangle rule, exact for degree 4: the tri6 consistent surface load integrand
/// N_i (x_xi cross x_eta) on a curved quadratic face is of degree 4.
const TriRule& tri_rule_degree4();

/// Shape functions and their derivatives with respect to (xi, eta, zeta) of a tet4 (4 nodes) or
/// tet10 (10 nodes) at barycentric coordinates L. N has nodes_per_element entries, dN is
/// nodes_per_element x 3.
void tet_shape(ElementType type, const Eigen::Vector4d& L, Eigen::VectorXd& N, Eigen::MatrixX3d& dN);

/// Shape functions and derivatives with respect to (xi, eta) of a tri3 (3 nodes) or tri6 (6 nodes).
void tri_shape(int nodes_per_face, const Eigen::Vector3d& L, Eigen::VectorXd& N, Eigen::MatrixX2d& dN);

/// Isotropic linear elasticity in Lame form: lambda = E nu / ((1 + nu)(1 - 2 nu)), mu = E / (2 (1 + nu)).
struct Lame {
  double lambda, mu;
};
Lame lame(const Material& material);

/// Element stiffness (3k x 3k) and consistent mass (3k x 3k, rho integral of N^T N) of element e,
/// dof order 3 * local node + component. Throws ModelError if the Jacobian determinant is not
/// positive at a quadrature point (an inverted or over-curved element).
void element_matrices(const Mesh& mesh, int e, const Lame& lame, double density, Eigen::MatrixXd& Ke,
                      Eigen::MatrixXd& Me);

/// Surface integral of N_a g(x) over the given boundary faces, for the nodes a of those faces:
/// returns per face node (mesh node index) the vector integral of N_a n dA (n the face's outward
/// normal by the right-hand rule of mesh.boundary) and the total area. Exact for curved tri6
/// faces (degree 4 rule). Used for the pressure loads B_p and the area-weighted contact loads A_e.
struct SurfaceMoments {
  std::vector<int> nodes;              ///< sorted unique mesh node indices touched by the faces
  Eigen::Matrix3Xd normal_moment;      ///< column per entry of `nodes`: integral of N_a n dA
  Eigen::VectorXd area_moment;         ///< per entry of `nodes`: integral of N_a dA
  double area = 0.0;                   ///< total area of the faces
};
SurfaceMoments surface_moments(const Mesh& mesh, const std::vector<int>& faces);

/// Contact group `spec` (MATH.md §1, A_e): the uniform traction f / area over the boundary faces
/// the region selects, distributed consistently; equal split over the selected nodes if the region
/// selects nodes but no whole face. Clamped dofs dropped. Throws ModelError naming the contact.
ContactGroup contact_group(const Mesh& mesh, const ContactSpec& spec, const std::vector<int>& free_of_global,
                           int n);

/// One column of B_p (MATH.md §1): consistent load of unit pressure on the chamber's cavity faces,
/// -integral of N_a n_out dA (pressure pushes the wall into the material). Throws ModelError
/// naming the chamber if its surface selects no face.
Eigen::VectorXd chamber_load(const Mesh& mesh, const ChamberSpec& spec, const std::vector<int>& free_of_global,
                             int n, Chamber& chamber);

}  // namespace proprio::codegen::fem_detail
