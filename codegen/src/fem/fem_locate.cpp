// Point interpolation (MATH.md §10: a point's displacement is its element's interpolation of the
// nodal displacements): locate the element containing a point, evaluate its shape functions.
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "fem_detail.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/fem.hpp"

namespace proprio::codegen {
namespace {

/// Barycentric coordinates of x in the straight tet of element e's four vertices.
Eigen::Vector4d vertex_barycentric(const Mesh& mesh, int e, const Eigen::Vector3d& x) {
  const Eigen::Vector3d x0 = mesh.nodes.col(mesh.elements(0, e));
  Eigen::Matrix3d T;
  for (int a = 1; a < 4; ++a) T.col(a - 1) = mesh.nodes.col(mesh.elements(a, e)) - x0;
  const Eigen::Vector3d xi = T.partialPivLu().solve(x - x0);
  return {1.0 - xi.sum(), xi[0], xi[1], xi[2]};
}

/// Barycentric coordinates of x under element e's isoparametric map (Newton from the straight-tet
/// guess; one step for a straight-sided tet10, where the map is affine).
Eigen::Vector4d element_barycentric(const Mesh& mesh, int e, const Eigen::Vector3d& x) {
  Eigen::Vector4d L = vertex_barycentric(mesh, e, x);
  if (mesh.element == ElementType::tet4) return L;
  Eigen::Matrix3Xd X(3, 10);
  for (int a = 0; a < 10; ++a) X.col(a) = mesh.nodes.col(mesh.elements(a, e));
  const double scale = (X.col(1) - X.col(0)).norm();
  Eigen::VectorXd N;
  Eigen::MatrixX3d dN;
  for (int iteration = 0; iteration < 30; ++iteration) {
    fem_detail::tet_shape(ElementType::tet10, L, N, dN);
    const Eigen::Vector3d residual = x - X * N;
    const Eigen::Vector3d step = (X * dN).partialPivLu().solve(residual);
    L.tail<3>() += step;
    L[0] = 1.0 - L.tail<3>().sum();
    if (residual.norm() <= 1e-14 * scale || !step.allFinite()) break;
  }
  return L;
}

/// Closest point to p on the triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5).
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

/// Default tolerance: half the mean edge of the boundary faces, which bounds the chord error of a
/// faceted curved surface (a sensor site placed on the true surface of a cylinder, say).
double default_tolerance(const Mesh& mesh) {
  double sum = 0.0;
  for (int f = 0; f < mesh.boundary.cols(); ++f)
    for (int k = 0; k < 3; ++k)
      sum += (mesh.nodes.col(mesh.boundary(k, f)) - mesh.nodes.col(mesh.boundary((k + 1) % 3, f))).norm();
  return mesh.boundary.cols() > 0 ? 0.5 * sum / (3.0 * static_cast<double>(mesh.boundary.cols())) : 0.0;
}

std::string format_point(const Eigen::Vector3d& x) {
  std::ostringstream out;
  out.precision(6);
  out << "(" << x[0] << ", " << x[1] << ", " << x[2] << ")";
  return out.str();
}

}  // namespace

SparseMatrix point_interpolation(const FemModel& model, const Eigen::Vector3d& point, double tolerance) {
  const Mesh& mesh = model.mesh;
  if (!point.allFinite()) throw ModelError("point_interpolation: the point " + format_point(point) + " is not finite");
  if (tolerance < 0.0) tolerance = default_tolerance(mesh);
  constexpr double inside = -1e-10;  // barycentric slack for points on a shared face

  // Candidates by the straight geometry of the vertices (exact for tet4 and straight tet10),
  // refined by the isoparametric inverse for curved tet10 near the boundary.
  int element = -1;
  Eigen::Vector4d L;
  double best = -std::numeric_limits<double>::infinity();
  for (int e = 0; e < mesh.element_count(); ++e) {
    const Eigen::Vector4d linear = vertex_barycentric(mesh, e, point);
    if (linear.minCoeff() < -0.25) continue;
    const Eigen::Vector4d exact = element_barycentric(mesh, e, point);
    if (exact.allFinite() && exact.minCoeff() > best) {
      best = exact.minCoeff();
      element = e;
      L = exact;
    }
    if (best >= 0.0) break;
  }

  if (best < inside) {
    // Outside every element: take the nearest point of the boundary, if within tolerance.
    double distance = std::numeric_limits<double>::infinity();
    Eigen::Vector3d nearest;
    int face = -1;
    for (int f = 0; f < mesh.boundary.cols(); ++f) {
      const Eigen::Vector3d q = closest_on_triangle(point, mesh.nodes.col(mesh.boundary(0, f)),
                                                    mesh.nodes.col(mesh.boundary(1, f)),
                                                    mesh.nodes.col(mesh.boundary(2, f)));
      const double d = (q - point).norm();
      if (d < distance) {
        distance = d;
        nearest = q;
        face = f;
      }
    }
    if (face < 0 || distance > tolerance)
      throw ModelError("point " + format_point(point) + " is outside the mesh: " +
                       (face < 0 ? std::string("the mesh has no boundary faces")
                                 : "distance " + std::to_string(distance) + " m to the nearest boundary face > tolerance " +
                                       std::to_string(tolerance) + " m"));
    // The element owning that face (it has all three of the face's vertices).
    element = -1;
    for (int e = 0; e < mesh.element_count() && element < 0; ++e) {
      int shared = 0;
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 4; ++a) shared += mesh.elements(a, e) == mesh.boundary(k, face);
      if (shared == 3) element = e;
    }
    if (element < 0)
      throw ModelError("mesh: boundary face " + std::to_string(face) + " belongs to no element");
    L = vertex_barycentric(mesh, element, nearest).cwiseMax(0.0);
    L /= L.sum();
  }

  Eigen::VectorXd N;
  Eigen::MatrixX3d dN;
  fem_detail::tet_shape(mesh.element, L, N, dN);
  std::vector<Eigen::Triplet<double>> triplets;
  for (int a = 0; a < mesh.nodes_per_element(); ++a) {
    if (N[a] == 0.0) continue;
    for (int c = 0; c < 3; ++c) {
      const int dof = model.free_of_global[static_cast<std::size_t>(3 * mesh.elements(a, element) + c)];
      if (dof >= 0) triplets.emplace_back(c, dof, N[a]);  // clamped dofs have zero displacement
    }
  }
  SparseMatrix P(3, model.n());
  P.setFromTriplets(triplets.begin(), triplets.end());
  return P;
}

}  // namespace proprio::codegen
