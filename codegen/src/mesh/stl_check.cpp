// STL reading and checks before gmsh (stl.hpp).
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/robot.hpp"
#include "proprio/codegen/stl.hpp"

namespace proprio::codegen {
namespace {

[[noreturn]] void fail(const std::string& name, const std::string& what) {
  throw MeshError("STL file '" + name + "' " + what);
}

std::string point_text(const Eigen::Vector3d& p) {
  std::ostringstream os;
  os << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return os.str();
}

void check_count(long count, const std::string& name) {
  if (count > kMaxStlTriangles)
    fail(name, "holds " + std::to_string(count) + " triangles, more than the " + std::to_string(kMaxStlTriangles) +
                   " allowed (a surface remeshed at mesh.size needs far fewer)");
}

StlSurface parse_binary(const std::string& bytes, const std::string& name) {
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  check_count(count, name);
  StlSurface s;
  s.corners.resize(3, 3 * static_cast<Eigen::Index>(count));
  for (std::uint32_t t = 0; t < count; ++t) {
    const char* facet = bytes.data() + 84 + 50 * static_cast<std::size_t>(t) + 12;  // after the normal
    for (int k = 0; k < 9; ++k) {
      float v = 0.0f;
      std::memcpy(&v, facet + 4 * k, 4);
      s.corners(k % 3, 3 * static_cast<Eigen::Index>(t) + k / 3) = v;
    }
  }
  return s;
}

StlSurface parse_ascii(const std::string& bytes, const std::string& name) {
  std::istringstream in(bytes);
  std::vector<double> xyz;
  StlSurface s;
  std::string line, word;
  int corners = 0;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream words(line);
    if (!(words >> word)) continue;
    if (word == "facet") {
      if (corners != 3 * static_cast<int>(s.lines.size()))
        fail(name, "line " + std::to_string(number) + ": a facet before the last one's third vertex");
      s.lines.push_back(number);
      check_count(static_cast<long>(s.lines.size()), name);
    } else if (word == "vertex") {
      if (s.lines.empty() || corners == 3 * static_cast<int>(s.lines.size()))
        fail(name, "line " + std::to_string(number) + ": a vertex outside a facet, or a facet's fourth vertex");
      std::string rest;
      double v[3];
      for (double& c : v) {
        std::string token;
        char* end = nullptr;
        if (!(words >> token) || (c = std::strtod(token.c_str(), &end), end != token.c_str() + token.size()))
          fail(name, "line " + std::to_string(number) + ": expected 'vertex x y z' with three numbers");
      }
      if (words >> rest) fail(name, "line " + std::to_string(number) + ": expected 'vertex x y z' with three numbers");
      if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
        fail(name, "line " + std::to_string(number) + ": vertex " + point_text({v[0], v[1], v[2]}) +
                       " is not finite: every coordinate must be a finite number");
      xyz.insert(xyz.end(), v, v + 3);
      ++corners;
    }
  }
  if (corners != 3 * static_cast<int>(s.lines.size())) fail(name, "ends inside a facet (it is truncated)");
  s.corners = Eigen::Map<const Eigen::Matrix3Xd>(xyz.data(), 3, static_cast<Eigen::Index>(xyz.size() / 3));
  return s;
}

}  // namespace

std::string StlSurface::describe(int t) const {
  std::string d = "triangle " + std::to_string(t + 1);
  if (static_cast<std::size_t>(t) < lines.size()) d += " (line " + std::to_string(lines[static_cast<std::size_t>(t)]) + ")";
  return d;
}

StlSurface parse_stl(const std::string& bytes, const std::string& name) {
  // A binary STL's size is 84 + 50 N for its header count N (its header may begin with "solid"
  // too, so the size decides first).
  StlSurface s;
  std::uint32_t count = 0;
  if (bytes.size() >= 84) std::memcpy(&count, bytes.data() + 80, 4);
  const std::size_t first = bytes.find_first_not_of(" \t\r\n");
  if (bytes.size() >= 84 && bytes.size() == 84 + 50 * static_cast<std::size_t>(count)) {
    s = parse_binary(bytes, name);
  } else if (first != std::string::npos && bytes.compare(first, 5, "solid") == 0 &&
             bytes.find('\0') == std::string::npos) {
    s = parse_ascii(bytes, name);
  } else if (bytes.size() >= 84) {
    fail(name, "is neither an ASCII STL (starting with 'solid') nor a binary one: its header counts " +
                   std::to_string(count) + " triangles, which need " + std::to_string(84 + 50 * static_cast<std::size_t>(count)) +
                   " bytes, but it has " + std::to_string(bytes.size()));
  } else {
    fail(name, "is neither an ASCII STL (starting with 'solid') nor a binary one (shorter than a binary header)");
  }
  if (s.triangles() == 0) fail(name, "holds no triangles");
  if (!s.corners.allFinite())
    for (int t = 0; t < s.triangles(); ++t)
      if (!s.corners.middleCols(3 * t, 3).allFinite())
        fail(name, s.describe(t) + " has a corner that is not finite: every coordinate must be a finite number");
  return s;
}

StlSurface read_stl(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::error_code ec;
  if (!in || std::filesystem::is_directory(file, ec)) fail(file.string(), "cannot be read");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return parse_stl(bytes.str(), file.string());
}

void check_stl_surface(const StlSurface& s, double scale, const std::string& name) {
  const Eigen::Vector3d lo = s.corners.rowwise().minCoeff(), hi = s.corners.rowwise().maxCoeff();
  const double diagonal = (hi - lo).norm();
  const double extent = scale * (hi - lo).maxCoeff();
  if (!(extent >= limits::length_min && extent <= limits::length_max)) {
    std::ostringstream os;
    os << "spans " << extent << " m (the largest side of its bounding box, times geometry.scale " << scale
       << "); a body must span between " << limits::length_min << " and " << limits::length_max
       << " m (docs/robot-file.md, \"Limits\")" << (extent > limits::length_max ? ": is the file in millimetres (scale: 0.001)?" : "");
    fail(name, os.str());
  }
  const int T = s.triangles();
  for (int t = 0; t < T; ++t) {
    const Eigen::Vector3d a = s.corners.col(3 * t), b = s.corners.col(3 * t + 1), c = s.corners.col(3 * t + 2);
    if (!(0.5 * (b - a).cross(c - a).norm() > 1e-12 * diagonal * diagonal))
      fail(name, s.describe(t) + " has zero area (corners " + point_text(a) + ", " + point_text(b) + ", " +
                     point_text(c) + "): remove degenerate triangles before meshing");
  }
  // Corners shared exactly: STL writers repeat a vertex's coordinates bit for bit.
  std::map<std::array<double, 3>, int> index;
  std::vector<int> vertex(static_cast<std::size_t>(3 * T));
  for (int k = 0; k < 3 * T; ++k)
    vertex[static_cast<std::size_t>(k)] =
        index.try_emplace({s.corners(0, k), s.corners(1, k), s.corners(2, k)}, static_cast<int>(index.size())).first->second;
  // A closed, manifold surface has every edge shared by exactly two triangles.
  std::map<std::pair<int, int>, int> edge_use;
  for (int t = 0; t < T; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = vertex[static_cast<std::size_t>(3 * t + k)], b = vertex[static_cast<std::size_t>(3 * t + (k + 1) % 3)];
      ++edge_use[{std::min(a, b), std::max(a, b)}];
    }
  int open = 0, nonmanifold = 0;
  std::pair<int, int> first_bad{0, 0};
  for (const auto& [e, count] : edge_use) {
    if (count == 2) continue;
    if (open + nonmanifold == 0) first_bad = e;
    (count == 1 ? open : nonmanifold) += 1;
  }
  if (open + nonmanifold > 0) {
    Eigen::Vector3d at = Eigen::Vector3d::Zero();
    for (const auto& [p, i] : index)
      if (i == first_bad.first) at = scale * Eigen::Vector3d(p[0], p[1], p[2]);
    fail(name, "is not watertight: " + std::to_string(open) + " open edge(s) and " + std::to_string(nonmanifold) +
                   " non-manifold edge(s); first at " + point_text(at));
  }
  // One connected piece: union-find over the vertices of each triangle.
  std::vector<int> parent(index.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto root = [&](int v) {
    while (parent[static_cast<std::size_t>(v)] != v) v = parent[static_cast<std::size_t>(v)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
    return v;
  };
  for (int k = 0; k < 3 * T; ++k)
    parent[static_cast<std::size_t>(root(vertex[static_cast<std::size_t>(k)]))] = root(vertex[static_cast<std::size_t>(3 * (k / 3))]);
  const int piece = root(vertex[0]);
  for (int t = 1; t < T; ++t)
    if (root(vertex[static_cast<std::size_t>(3 * t)]) != piece)
      fail(name, "is in more than one piece: " + s.describe(t) + " is not connected to triangle 1; a robot's body must be one piece");
}

}  // namespace proprio::codegen
