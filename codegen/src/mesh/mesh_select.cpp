// Node and boundary-face selection by Region (robot.hpp): clamped sets, contact groups, chambers.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/mesh.hpp"

namespace proprio::codegen {
namespace {

double resolved_tolerance(const Mesh& m, const Region& r) {
  if (r.tolerance > 0.0) return r.tolerance;
  if (m.node_count() == 0) return 0.0;
  const Eigen::Vector3d lo = m.nodes.rowwise().minCoeff(), hi = m.nodes.rowwise().maxCoeff();
  return 1e-6 * (hi - lo).norm();
}

std::string describe(const Region& r) {
  std::ostringstream os;
  const auto v = [&](const Eigen::Vector3d& x) { os << "[" << x.x() << ", " << x.y() << ", " << x.z() << "]"; };
  switch (r.kind) {
    case Region::Kind::plane: os << "plane through "; v(r.point); os << " with normal "; v(r.normal); break;
    case Region::Kind::box: os << "box "; v(r.min); os << " .. "; v(r.max); break;
    case Region::Kind::band:
      os << "surface band " << "xyz"[r.axis] << " in [" << r.from << ", " << r.to << "]";
      break;
    case Region::Kind::group: os << "surface group '" << r.group << "'"; break;
  }
  return os.str();
}

const std::vector<int>& group_faces(const Mesh& m, const Region& r, const std::string& what) {
  const auto it = m.surface_groups.find(r.group);
  if (it == m.surface_groups.end()) {
    std::string names;
    for (const auto& [name, faces] : m.surface_groups) names += (names.empty() ? "" : ", ") + name;
    throw ModelError(what + ": the mesh has no surface group '" + r.group + "' (it has: " +
                     (names.empty() ? std::string("none") : names) + ")");
  }
  return it->second;
}

/// Per-node membership of a geometric region (not group).
std::vector<char> geometric_mask(const Mesh& m, const Region& r) {
  const double tol = resolved_tolerance(m, r);
  std::vector<char> in(static_cast<std::size_t>(m.node_count()), 0);
  std::vector<char> on_boundary;
  if (r.kind == Region::Kind::band) {
    on_boundary.assign(in.size(), 0);
    for (int f = 0; f < m.boundary.cols(); ++f)
      for (int k = 0; k < m.boundary.rows(); ++k) on_boundary[m.boundary(k, f)] = 1;
  }
  for (int i = 0; i < m.node_count(); ++i) {
    const Eigen::Vector3d x = m.nodes.col(i);
    switch (r.kind) {
      case Region::Kind::plane: in[i] = std::abs((x - r.point).dot(r.normal)) <= tol; break;
      case Region::Kind::box:
        in[i] = ((x.array() >= r.min.array() - tol) && (x.array() <= r.max.array() + tol)).all();
        break;
      case Region::Kind::band:
        in[i] = on_boundary[i] && x[r.axis] >= r.from - tol && x[r.axis] <= r.to + tol;
        break;
      case Region::Kind::group: break;
    }
  }
  return in;
}

[[noreturn]] void none_selected(const Mesh& m, const Region& r, const std::string& what, const char* kind) {
  std::ostringstream os;
  const Eigen::Vector3d lo = m.nodes.rowwise().minCoeff(), hi = m.nodes.rowwise().maxCoeff();
  os << what << ": the " << describe(r) << " selects no " << kind << " (tolerance "
     << resolved_tolerance(m, r) << " m; the mesh spans [" << lo.x() << ", " << lo.y() << ", " << lo.z()
     << "] .. [" << hi.x() << ", " << hi.y() << ", " << hi.z() << "])";
  throw ModelError(os.str());
}

}  // namespace

std::vector<int> select_nodes(const Mesh& m, const Region& r, const std::string& what) {
  std::vector<int> out;
  if (r.kind == Region::Kind::group) {
    for (int f : group_faces(m, r, what))
      for (int k = 0; k < m.boundary.rows(); ++k) out.push_back(m.boundary(k, f));
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  } else {
    const auto in = geometric_mask(m, r);
    for (int i = 0; i < m.node_count(); ++i)
      if (in[i]) out.push_back(i);
  }
  if (out.empty()) none_selected(m, r, what, "node");
  return out;
}

std::vector<int> select_faces(const Mesh& m, const Region& r, const std::string& what) {
  std::vector<int> out;
  if (r.kind == Region::Kind::group) {
    out = group_faces(m, r, what);
  } else {
    const auto in = geometric_mask(m, r);
    for (int f = 0; f < m.boundary.cols(); ++f) {
      bool all = true;
      for (int k = 0; k < m.boundary.rows() && all; ++k) all = in[m.boundary(k, f)];
      if (all) out.push_back(f);
    }
  }
  if (out.empty()) none_selected(m, r, what, "boundary face");
  return out;
}

}  // namespace proprio::codegen
