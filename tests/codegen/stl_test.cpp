// STL reading and checks before gmsh (codegen/src/mesh/stl_check.cpp, issue 24): every bad
// surface is refused with the file, the triangle and (ASCII) the line, without meshing.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/stl.hpp"
#include "support/error_message.hpp"

using namespace proprio::codegen;
using proprio::codegen::test::error_message;

namespace {

using Triangle = std::array<std::array<double, 3>, 3>;

/// The 12 triangles of the cube [x0, x0 + a]^3.
std::vector<Triangle> cube(double a, double x0 = 0.0) {
  std::vector<Triangle> t;
  const auto p = [&](int i, int j, int k) { return std::array<double, 3>{x0 + a * i, x0 + a * j, x0 + a * k}; };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      std::array<std::array<double, 3>, 4> q;
      for (int c = 0; c < 4; ++c) {
        int ijk[3];
        ijk[axis] = side;
        ijk[(axis + 1) % 3] = c == 1 || c == 2;
        ijk[(axis + 2) % 3] = c >= 2;
        q[static_cast<std::size_t>(c)] = p(ijk[0], ijk[1], ijk[2]);
      }
      t.push_back({q[0], q[1], q[2]});
      t.push_back({q[0], q[2], q[3]});
    }
  return t;
}

/// ASCII STL text; each facet takes 7 lines, so triangle t's `facet` is on line 2 + 7 t.
std::string ascii(const std::vector<Triangle>& tris) {
  std::ostringstream os;
  os.precision(17);
  os << "solid test\n";
  for (const Triangle& t : tris) {
    os << "  facet normal 0 0 0\n    outer loop\n";
    for (const auto& v : t) os << "      vertex " << v[0] << " " << v[1] << " " << v[2] << "\n";
    os << "    endloop\n  endfacet\n";
  }
  os << "endsolid test\n";
  return os.str();
}

std::string binary(const std::vector<Triangle>& tris) {
  std::string b(80, ' ');
  const auto count = static_cast<std::uint32_t>(tris.size());
  b.append(reinterpret_cast<const char*>(&count), 4);
  for (const Triangle& t : tris) {
    b.append(12, '\0');
    for (const auto& v : t)
      for (double x : v) {
        const auto f = static_cast<float>(x);
        b.append(reinterpret_cast<const char*>(&f), 4);
      }
    b.append(2, '\0');
  }
  return b;
}

/// The message of parsing and checking `bytes` ("" if both pass).
std::string problem(const std::string& bytes, double scale = 1e-3) {
  return error_message([&] { check_stl_surface(parse_stl(bytes, "s.stl"), scale, "s.stl"); });
}

std::string replace_line(const std::string& text, int line, const std::string& with) {
  std::istringstream in(text);
  std::string out, l;
  for (int n = 1; std::getline(in, l); ++n) out += (n == line ? with : l) + "\n";
  return out;
}

}  // namespace

TEST(StlTest, CubesReadAsWritten) {
  for (const std::string& bytes : {ascii(cube(10.0)), binary(cube(10.0))}) {
    const StlSurface s = parse_stl(bytes, "cube.stl");
    ASSERT_EQ(s.triangles(), 12);
    EXPECT_EQ(s.corners.maxCoeff(), 10.0);
    EXPECT_EQ(problem(bytes), "");
  }
  EXPECT_EQ(parse_stl(ascii(cube(10.0)), "c").describe(2), "triangle 3 (line 16)");
  EXPECT_EQ(parse_stl(binary(cube(10.0)), "c").describe(2), "triangle 3");
}

TEST(StlTest, EachBadSurfaceIsRefusedByTriangleAndLine) {
  const std::string good = ascii(cube(10.0));
  std::vector<Triangle> flat = cube(10.0);
  flat.push_back({{{0, 0, 0}, {5, 5, 5}, {10, 10, 10}}});  // collinear corners
  std::vector<Triangle> open = cube(10.0);
  open.pop_back();
  std::vector<Triangle> two = cube(10.0);
  for (const Triangle& t : cube(10.0, 20.0)) two.push_back(t);
  std::vector<Triangle> bad_float = cube(10.0);
  bad_float[2][1][0] = std::numeric_limits<double>::quiet_NaN();
  std::string huge_count = binary(cube(10.0));
  const std::uint32_t lie = 1000000000;
  std::memcpy(huge_count.data() + 80, &lie, 4);
  struct Case {
    std::string name, bytes, message;
    double scale = 1e-3;
  };
  const std::vector<Case> cases = {
      {"NaN vertex", replace_line(good, 4, "      vertex nan 0 0"), "STL file 's.stl' line 4: vertex (nan, 0, 0) is not finite: every coordinate must be a finite number"},
      {"inf vertex", replace_line(good, 5, "      vertex 0 inf 0"), "STL file 's.stl' line 5: vertex (0, inf, 0) is not finite"},
      {"overflowing vertex", replace_line(good, 6, "      vertex 0 0 1e999"), "STL file 's.stl' line 6: vertex (0, 0, inf) is not finite"},
      {"two numbers", replace_line(good, 4, "      vertex 0 0"), "STL file 's.stl' line 4: expected 'vertex x y z' with three numbers"},
      {"four numbers", replace_line(good, 4, "      vertex 0 0 0 0"), "STL file 's.stl' line 4: expected 'vertex x y z' with three numbers"},
      {"a word", replace_line(good, 4, "      vertex 0 zero 0"), "STL file 's.stl' line 4: expected 'vertex x y z' with three numbers"},
      {"fourth vertex", replace_line(good, 7, "      vertex 1 1 1"), "STL file 's.stl' line 7: a vertex outside a facet, or a facet's fourth vertex"},
      {"truncated", good.substr(0, good.find("vertex", good.find("vertex") + 1)), "STL file 's.stl' ends inside a facet (it is truncated)"},
      {"no triangles", "solid empty\nendsolid empty\n", "STL file 's.stl' holds no triangles"},
      {"garbage", "this is not an STL file\n garbage\n", "STL file 's.stl' is neither an ASCII STL (starting with 'solid') nor a binary one (shorter than a binary header)"},
      {"empty", "", "STL file 's.stl' is neither an ASCII STL"},
      {"binary count", huge_count, "STL file 's.stl' is neither an ASCII STL (starting with 'solid') nor a binary one: its header counts 1000000000 triangles, which need 50000000084 bytes, but it has 684"},
      {"binary NaN", binary(bad_float), "STL file 's.stl' triangle 3 has a corner that is not finite"},
      {"zero area", ascii(flat), "STL file 's.stl' triangle 13 (line 86) has zero area (corners (0, 0, 0), (5, 5, 5), (10, 10, 10)): remove degenerate triangles before meshing"},
      {"zero area binary", binary(flat), "STL file 's.stl' triangle 13 has zero area"},
      {"open", ascii(open), "STL file 's.stl' is not watertight: 3 open edge(s) and 0 non-manifold edge(s); first at"},
      {"two pieces", ascii(two), "STL file 's.stl' is in more than one piece: triangle 13 (line 86) is not connected to triangle 1; a robot's body must be one piece"},
      {"30 mm read as metres", ascii(cube(30.0)), "STL file 's.stl' spans 30 m (the largest side of its bounding box, times geometry.scale 1); a body must span between 0.0001 and 10 m (docs/robot-file.md, \"Limits\"): is the file in millimetres (scale: 0.001)?", 1.0},
      {"microscopic", ascii(cube(1e-3)), "STL file 's.stl' spans 1e-06 m (the largest side of its bounding box, times geometry.scale 0.001); a body must span between 0.0001 and 10 m"},
  };
  for (const Case& c : cases) {
    const std::string m = problem(c.bytes, c.scale);
    EXPECT_EQ(m.find(c.message), 0u) << c.name << "\n  got: " << m;
  }
  EXPECT_EQ(problem(good, 1.0), "") << "10 m, the limit itself";
}
