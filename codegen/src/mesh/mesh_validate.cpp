// Mesh checks, quality figures and boundary extraction: independent of gmsh, so they apply to
// every mesh however it was made.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/mesh.hpp"

namespace proprio::codegen {
namespace {

Eigen::Vector3d vertex(const Mesh& m, int e, int k) { return m.nodes.col(m.elements(k, e)); }

/// Jacobian determinant of the tet10 map at natural coordinates (L1, L2, L3), L0 = 1 - L1 - L2 - L3.
/// With curved (geometry-following) mid-nodes the element can fold even when its vertices are
/// positively oriented; the quadratic map's Jacobian is checked at the ten nodes.
double tet10_jacobian(const Mesh& m, int e, double l1, double l2, double l3) {
  const double l0 = 1.0 - l1 - l2 - l3;
  const std::array<double, 4> L = {l0, l1, l2, l3};
  // dN/dL_i for the quadratic tet in barycentric form, then chain rule to (L1, L2, L3).
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  const auto add = [&](int node, const Eigen::Vector3d& grad) { J += m.nodes.col(m.elements(node, e)) * grad.transpose(); };
  // Gradients of L_i w.r.t. (L1, L2, L3).
  const std::array<Eigen::Vector3d, 4> dL = {Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 0, 0),
                                             Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1)};
  for (int i = 0; i < 4; ++i) add(i, (4.0 * L[i] - 1.0) * dL[i]);
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b) add(tet10_edge_node(a, b), 4.0 * (L[a] * dL[b] + L[b] * dL[a]));
  return J.determinant();
}

}  // namespace

double element_min_jacobian(const Mesh& m, int e) {
  if (m.element != ElementType::tet10) return 6.0 * element_volume(m, e);
  // Nodes of the reference tet10 in (L1, L2, L3).
  static const double pts[10][3] = {{0, 0, 0},   {1, 0, 0},  {0, 1, 0},  {0, 0, 1},    {.5, 0, 0},
                                    {.5, .5, 0}, {0, .5, 0}, {0, 0, .5}, {.5, 0, .5}, {0, .5, .5}};
  double j = std::numeric_limits<double>::infinity();
  for (const auto& p : pts) j = std::min(j, tet10_jacobian(m, e, p[0], p[1], p[2]));
  return j;
}

double element_volume(const Mesh& m, int e) {
  const Eigen::Vector3d v0 = vertex(m, e, 0);
  return (vertex(m, e, 1) - v0).cross(vertex(m, e, 2) - v0).dot(vertex(m, e, 3) - v0) / 6.0;
}

void validate_mesh(const Mesh& m) {
  const int npe = m.nodes_per_element();
  if (m.elements.rows() != npe)
    throw MeshError("mesh: elements have " + std::to_string(m.elements.rows()) + " rows, expected " +
                    std::to_string(npe));
  if (m.element_count() == 0) throw MeshError("mesh: has no elements");
  const int N = m.node_count();
  for (int e = 0; e < m.element_count(); ++e)
    for (int k = 0; k < npe; ++k)
      if (m.elements(k, e) < 0 || m.elements(k, e) >= N)
        throw MeshError("mesh: element " + std::to_string(e) + " references node " +
                        std::to_string(m.elements(k, e)) + ", outside 0.." + std::to_string(N - 1));

  std::vector<double> vol(static_cast<std::size_t>(m.element_count()));
  double sum = 0.0;
  for (int e = 0; e < m.element_count(); ++e) sum += std::abs(vol[e] = element_volume(m, e));
  const double mean = sum / m.element_count();
  for (int e = 0; e < m.element_count(); ++e) {
    std::ostringstream os;
    os.precision(3);
    if (vol[e] < 0.0) {
      os << "mesh: element " << e << " is inverted (volume " << vol[e] << " m^3 < 0)";
      throw MeshError(os.str());
    }
    if (vol[e] <= 1e-12 * mean) {
      os << "mesh: element " << e << " is degenerate (volume " << vol[e] << " m^3, mean " << mean << ")";
      throw MeshError(os.str());
    }
  }
  if (npe == 10)
    for (int e = 0; e < m.element_count(); ++e) {
      const double j = element_min_jacobian(m, e);
      if (!(j > 1e-12 * 6.0 * mean)) {
        std::ostringstream os;
        os.precision(3);
        os << "mesh: element " << e << " is inverted inside (curved tet10 whose Jacobian reaches " << j
           << " m^3 at a node)";
        throw MeshError(os.str());
      }
    }

  std::vector<char> used(static_cast<std::size_t>(N), 0);
  for (int e = 0; e < m.element_count(); ++e)
    for (int k = 0; k < npe; ++k) used[m.elements(k, e)] = 1;
  for (int i = 0; i < N; ++i)
    if (!used[i]) throw MeshError("mesh: node " + std::to_string(i) + " is used by no element");

  // Connected pieces: union-find over nodes joined by the elements that share them.
  std::vector<int> parent(static_cast<std::size_t>(N));
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (int e = 0; e < m.element_count(); ++e)
    for (int k = 1; k < npe; ++k) parent[find(m.elements(k, e))] = find(m.elements(0, e));
  const int root = find(m.elements(0, 0));
  int pieces = 1, other = -1;
  std::vector<char> seen(static_cast<std::size_t>(N), 0);
  seen[root] = 1;
  for (int e = 0; e < m.element_count(); ++e) {
    const int r = find(m.elements(0, e));
    if (!seen[r]) {
      seen[r] = 1;
      ++pieces;
      if (other < 0) other = e;
    }
  }
  if (pieces > 1)
    throw MeshError("mesh: is disconnected, " + std::to_string(pieces) + " pieces (element 0 and element " +
                    std::to_string(other) + " share no path of elements)");
}

MeshQuality mesh_quality(const Mesh& m) {
  MeshQuality q;
  if (m.element_count() == 0) return q;
  q.min_volume = q.min_edge = q.min_radius_ratio = std::numeric_limits<double>::infinity();
  q.max_volume = q.max_edge = -std::numeric_limits<double>::infinity();
  double edge_sum = 0.0, ratio_sum = 0.0;
  for (int e = 0; e < m.element_count(); ++e) {
    const double v = element_volume(m, e);
    q.min_volume = std::min(q.min_volume, v);
    q.max_volume = std::max(q.max_volume, v);
    q.total_volume += v;
    std::array<Eigen::Vector3d, 4> p;
    for (int k = 0; k < 4; ++k) p[k] = vertex(m, e, k);
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        const double l = (p[b] - p[a]).norm();
        q.min_edge = std::min(q.min_edge, l);
        q.max_edge = std::max(q.max_edge, l);
        edge_sum += l;
      }
    // Inradius 3V / (sum of face areas); circumradius from the centre c solving
    // 2 (p_i - p_0) . c = |p_i|^2 - |p_0|^2. Ratio 3 r_in / r_out is 1 for a regular tet.
    double area = 0.0;
    for (const auto& f : kTetFaces) area += 0.5 * (p[f[1]] - p[f[0]]).cross(p[f[2]] - p[f[0]]).norm();
    Eigen::Matrix3d A;
    Eigen::Vector3d rhs;
    for (int i = 1; i < 4; ++i) {
      A.row(i - 1) = 2.0 * (p[i] - p[0]).transpose();
      rhs[i - 1] = p[i].squaredNorm() - p[0].squaredNorm();
    }
    const Eigen::Vector3d c = A.fullPivLu().solve(rhs);
    const double r_out = (c - p[0]).norm();
    const double r_in = area > 0.0 ? 3.0 * std::abs(v) / area : 0.0;
    const double ratio = r_out > 0.0 && std::isfinite(r_out) ? std::clamp(3.0 * r_in / r_out, 0.0, 1.0) : 0.0;
    q.min_radius_ratio = std::min(q.min_radius_ratio, ratio);
    ratio_sum += ratio;
  }
  q.mean_edge = edge_sum / (6.0 * m.element_count());
  q.mean_radius_ratio = ratio_sum / m.element_count();
  return q;
}

void compute_boundary(Mesh& m) {
  // Each face keyed by its sorted vertices; a face seen once is on the boundary. The first
  // occurrence keeps (element, local face) so the outward order of kTetFaces is preserved.
  std::map<std::array<int, 3>, std::pair<int, int>> once;  // key -> (element, local face), -1 if shared
  for (int e = 0; e < m.element_count(); ++e)
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> key = {m.elements(kTetFaces[f][0], e), m.elements(kTetFaces[f][1], e),
                                m.elements(kTetFaces[f][2], e)};
      std::sort(key.begin(), key.end());
      auto [it, inserted] = once.emplace(key, std::make_pair(e, f));
      if (!inserted) it->second.first = -1;
    }
  std::vector<std::pair<int, int>> faces;
  for (const auto& [key, ef] : once)
    if (ef.first >= 0) faces.push_back(ef);
  std::sort(faces.begin(), faces.end());
  const bool quadratic = m.element == ElementType::tet10;
  m.boundary.resize(quadratic ? 6 : 3, static_cast<Eigen::Index>(faces.size()));
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const auto [e, f] = faces[i];
    const int* v = kTetFaces[f];
    const auto col = static_cast<Eigen::Index>(i);
    for (int k = 0; k < 3; ++k) m.boundary(k, col) = m.elements(v[k], e);
    if (quadratic) {
      m.boundary(3, col) = m.elements(tet10_edge_node(v[0], v[1]), e);
      m.boundary(4, col) = m.elements(tet10_edge_node(v[1], v[2]), e);
      m.boundary(5, col) = m.elements(tet10_edge_node(v[0], v[2]), e);
    }
  }
  m.surface_groups.clear();
}

}  // namespace proprio::codegen
