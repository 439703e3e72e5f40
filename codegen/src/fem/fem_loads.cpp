// Surface loads of the linear FEM (MATH.md §1): contact-group load matrices A_e (area-weighted,
// consistent with the surface interpolation, resultant = f) and chamber pressure loads B_p
// (consistent surface load, integral of N_a n dA).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fem_detail.hpp"
#include "proprio/codegen/error.hpp"

namespace proprio::codegen::fem_detail {

SurfaceMoments surface_moments(const Mesh& mesh, const std::vector<int>& faces) {
  const int k = static_cast<int>(mesh.boundary.rows());
  if (k != 3 && k != 6)
    throw ModelError("mesh boundary faces have " + std::to_string(k) + " nodes; expected 3 (tri3) or 6 (tri6)");
  SurfaceMoments out;
  for (int f : faces)
    for (int a = 0; a < k; ++a) out.nodes.push_back(mesh.boundary(a, f));
  std::sort(out.nodes.begin(), out.nodes.end());
  out.nodes.erase(std::unique(out.nodes.begin(), out.nodes.end()), out.nodes.end());
  const auto slot = [&](int node) {
    return static_cast<int>(std::lower_bound(out.nodes.begin(), out.nodes.end(), node) - out.nodes.begin());
  };
  out.normal_moment.setZero(3, static_cast<Eigen::Index>(out.nodes.size()));
  out.area_moment.setZero(static_cast<Eigen::Index>(out.nodes.size()));

  Eigen::Matrix3Xd X(3, k);
  Eigen::VectorXd N;
  Eigen::MatrixX2d dN;
  for (int f : faces) {
    for (int a = 0; a < k; ++a) X.col(a) = mesh.nodes.col(mesh.boundary(a, f));
    for (const auto& qp : tri_rule_degree4()) {
      tri_shape(k, qp.barycentric, N, dN);
      // n dA = (x_xi x x_eta) dxi deta: outward by the right-hand rule of the face's node order.
      const Eigen::Matrix<double, 3, 2> T = X * dN;
      const Eigen::Vector3d area_vector = T.col(0).cross(T.col(1));
      const double dA = area_vector.norm();
      out.area += qp.weight * dA;
      for (int a = 0; a < k; ++a) {
        const int s = slot(mesh.boundary(a, f));
        out.normal_moment.col(s) += (qp.weight * N[a]) * area_vector;
        out.area_moment[s] += qp.weight * N[a] * dA;
      }
    }
  }
  return out;
}

namespace {

/// n x 3 matrix with weight w_a on the three dofs of node a (free dofs only): column c is the
/// nodal load of a unit force along axis c.
SparseMatrix force_distribution(const std::vector<int>& nodes, const Eigen::VectorXd& weights,
                                const std::vector<int>& free_of_global, int n) {
  std::vector<Eigen::Triplet<double>> triplets;
  const double scale = weights.cwiseAbs().maxCoeff();
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    // Vertex nodes of a flat tri6 carry exactly zero consistent load; keep the matrix free of
    // round-off entries there.
    if (std::abs(weights[static_cast<Eigen::Index>(i)]) <= 1e-14 * scale) continue;
    for (int c = 0; c < 3; ++c) {
      const int dof = free_of_global[static_cast<std::size_t>(3 * nodes[i] + c)];
      if (dof >= 0) triplets.emplace_back(dof, c, weights[static_cast<Eigen::Index>(i)]);
    }
  }
  SparseMatrix A(n, 3);
  A.setFromTriplets(triplets.begin(), triplets.end());
  return A;
}

}  // namespace

ContactGroup contact_group(const Mesh& mesh, const ContactSpec& spec, const std::vector<int>& free_of_global,
                           int n) {
  const std::string what = "contact '" + spec.name + "'";
  ContactGroup group;
  group.name = spec.name;
  // Throws ModelError naming the contact if its region selects no node.
  const std::vector<int> nodes = select_nodes(mesh, spec.region, what);
  std::vector<int> faces;
  try {
    faces = select_faces(mesh, spec.region, what);
  } catch (const ModelError&) {
    // Nodes but no whole boundary face (e.g. a box around a single node): equal split below.
  }
  if (!faces.empty()) {
    // Uniform traction f / area over the faces: nodal weight = integral of N_a dA / area. The
    // weights sum to 1 (sum_a N_a = 1 at every quadrature point), so the resultant is exactly f.
    const SurfaceMoments moments = surface_moments(mesh, faces);
    group.nodes = moments.nodes;
    group.A_e = force_distribution(moments.nodes, moments.area_moment / moments.area, free_of_global, n);
  } else {
    group.nodes = nodes;
    const Eigen::VectorXd weights =
        Eigen::VectorXd::Constant(static_cast<Eigen::Index>(nodes.size()), 1.0 / static_cast<double>(nodes.size()));
    group.A_e = force_distribution(nodes, weights, free_of_global, n);
  }
  if (group.A_e.nonZeros() == 0)
    throw ModelError(what + ": every node of its region is clamped, so no force can act on it");
  return group;
}

Eigen::VectorXd chamber_load(const Mesh& mesh, const ChamberSpec& spec, const std::vector<int>& free_of_global,
                             int n, Chamber& chamber) {
  chamber.name = spec.name;
  chamber.faces = select_faces(mesh, spec.surface, "chamber '" + spec.name + "'");
  const SurfaceMoments moments = surface_moments(mesh, chamber.faces);
  // Boundary faces are oriented outward from the material, i.e. into the cavity; the pressure
  // acts on the wall along -n_out, from the cavity into the material (positive p inflates).
  Eigen::VectorXd column = Eigen::VectorXd::Zero(n);
  for (std::size_t i = 0; i < moments.nodes.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const int dof = free_of_global[static_cast<std::size_t>(3 * moments.nodes[i] + c)];
      if (dof >= 0) column[dof] = -moments.normal_moment(c, static_cast<Eigen::Index>(i));
    }
  return column;
}

}  // namespace proprio::codegen::fem_detail
