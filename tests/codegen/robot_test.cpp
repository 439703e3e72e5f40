// Robot file parsing: the shipped examples, and each kind of bad input giving a RobotFileError
// that names the key and the problem.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/robot.hpp"
#include "support/error_message.hpp"

using namespace proprio::codegen;
using proprio::codegen::test::error_message;

namespace {

const std::string kMinimal = R"(
name: bar
geometry: {kind: cylinder, length: 0.15, radius: 0.005}
mesh: {element: tet10, size: 0.004}
material: {youngs_modulus: 1.0e5, poisson_ratio: 0.45, density: 1070}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 2]}}]
)";

/// The message of the RobotFileError that parsing `yaml` throws ("" if it does not throw).
std::string error_of(const std::string& yaml) {
  try {
    parse_robot(yaml);
  } catch (const RobotFileError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("WRONG ERROR TYPE: ") + e.what();
  }
  return "";
}

/// kMinimal with the first occurrence of `from` replaced by `to`.
std::string with(const std::string& from, const std::string& to) {
  std::string s = kMinimal;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

}  // namespace

TEST(RobotTest, MinimalFileGetsDefaults) {
  const RobotSpec r = parse_robot(kMinimal);
  EXPECT_EQ(r.name, "bar");
  EXPECT_EQ(r.geometry.kind, Geometry::Kind::cylinder);
  EXPECT_DOUBLE_EQ(r.geometry.length, 0.15);
  EXPECT_DOUBLE_EQ(r.geometry.radius, 0.005);
  EXPECT_EQ(r.mesh.element, ElementType::tet10);
  EXPECT_DOUBLE_EQ(r.mesh.size, 0.004);
  EXPECT_DOUBLE_EQ(r.material.youngs_modulus, 1e5);
  EXPECT_DOUBLE_EQ(r.material.rayleigh_mass, 0.0);
  ASSERT_EQ(r.fixed.size(), 1u);
  EXPECT_EQ(r.fixed[0].kind, Region::Kind::plane);
  EXPECT_NEAR(r.fixed[0].normal.z(), 1.0, 1e-15);  // normalised on parse
  EXPECT_TRUE(r.contacts.empty());
  EXPECT_TRUE(r.actuation.empty());
  EXPECT_DOUBLE_EQ(r.simulation.dt, 1e-3);
  EXPECT_DOUBLE_EQ(r.reduction.energy, 0.999);
  EXPECT_EQ(r.reduction.max_order, 20);
  EXPECT_EQ(r.reduction.output, ReductionSpec::Output::positions);
  EXPECT_FALSE(r.sensors.place.has_value());
}

TEST(RobotTest, BarExample) {
  const RobotSpec r = load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/bar.yaml");
  EXPECT_EQ(r.name, "bar");
  EXPECT_EQ(r.geometry.kind, Geometry::Kind::cylinder);
  EXPECT_DOUBLE_EQ(r.geometry.length, 0.15);
  EXPECT_DOUBLE_EQ(2 * r.geometry.radius, 0.01);
  EXPECT_EQ(r.mesh.element, ElementType::tet10);
  EXPECT_GE(r.material.youngs_modulus, 1e5);
  EXPECT_LE(r.material.youngs_modulus, 1e6);
  EXPECT_DOUBLE_EQ(r.material.poisson_ratio, 0.45);
  EXPECT_DOUBLE_EQ(r.material.density, 1070);
  EXPECT_GT(r.material.rayleigh_mass, 0.0);
  EXPECT_GT(r.material.rayleigh_stiffness, 0.0);
  ASSERT_EQ(r.contacts.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(r.contacts[i].name, "seg" + std::to_string(i));
    EXPECT_EQ(r.contacts[i].region.kind, Region::Kind::band);
    EXPECT_EQ(r.contacts[i].region.axis, 2);
    EXPECT_NEAR(r.contacts[i].region.from, 0.015 * i, 1e-12);
    EXPECT_NEAR(r.contacts[i].region.to, 0.015 * (i + 1), 1e-12);
  }
  EXPECT_FALSE(r.sensors.imus.empty());
  EXPECT_DOUBLE_EQ(r.simulation.dt, 1e-3);
  EXPECT_EQ(r.source.filename(), "bar.yaml");
}

TEST(RobotTest, PneuNetExample) {
  const RobotSpec r = load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/pneunet.yaml");
  EXPECT_EQ(r.name, "pneunet");
  EXPECT_EQ(r.geometry.kind, Geometry::Kind::pneunet);
  EXPECT_EQ(r.geometry.pneunet.chambers, 2);
  EXPECT_EQ(r.mesh.element, ElementType::tet10);
  ASSERT_EQ(r.actuation.size(), 2u);
  EXPECT_EQ(r.actuation[0].surface.kind, Region::Kind::group);
  EXPECT_EQ(r.actuation[0].surface.group, "chamber_0");
  EXPECT_EQ(r.actuation[1].surface.group, "chamber_1");
  ASSERT_FALSE(r.contacts.empty());
  EXPECT_EQ(r.contacts[0].name, "tip");
}

TEST(RobotTest, AllSectionsParse) {
  const RobotSpec r = parse_robot(kMinimal + R"(
contacts:
  - {name: tip, region: {plane: {point: [0, 0, 0.15], normal: [0, 0, 1]}, tolerance: 1.0e-5}}
  - {name: side, region: {box: {min: [-1, -1, 0.1], max: [1, 1, 0.12]}}}
  - {name: cav, region: {group: chamber_0}}
  - {segments: {axis: x, from: -0.005, to: 0.005, count: 4, prefix: s}}
actuation:
  - {name: ch0, surface: chamber_0}
  - {name: ch1, surface: {group: chamber_1}}
sensors: {imus: [{name: imu0, at: [0, 0.005, 0.05]}], place: 3}
simulation: {dt: 0.0005}
reduction: {energy: 0.99, max_order: 8, output: sensors}
)");
  ASSERT_EQ(r.contacts.size(), 7u);
  EXPECT_EQ(r.contacts[0].region.kind, Region::Kind::plane);
  EXPECT_DOUBLE_EQ(r.contacts[0].region.tolerance, 1e-5);
  EXPECT_EQ(r.contacts[1].region.kind, Region::Kind::box);
  EXPECT_DOUBLE_EQ(r.contacts[1].region.max.z(), 0.12);
  EXPECT_EQ(r.contacts[2].region.group, "chamber_0");
  EXPECT_EQ(r.contacts[3].name, "s0");
  EXPECT_EQ(r.contacts[6].name, "s3");
  EXPECT_EQ(r.contacts[6].region.axis, 0);
  EXPECT_NEAR(r.contacts[4].region.from, -0.0025, 1e-15);
  EXPECT_DOUBLE_EQ(r.contacts[6].region.to, 0.005);
  ASSERT_EQ(r.actuation.size(), 2u);
  EXPECT_EQ(r.actuation[0].surface.kind, Region::Kind::group);
  EXPECT_EQ(r.actuation[0].surface.group, "chamber_0");
  EXPECT_EQ(r.actuation[1].surface.group, "chamber_1");
  EXPECT_EQ(r.sensors.place.value(), 3);
  EXPECT_DOUBLE_EQ(r.simulation.dt, 5e-4);
  EXPECT_DOUBLE_EQ(r.reduction.energy, 0.99);
  EXPECT_EQ(r.reduction.max_order, 8);
  EXPECT_EQ(r.reduction.output, ReductionSpec::Output::sensors);
}

TEST(RobotTest, SegmentsExpandIntoCountBands) {
  const RobotSpec r = parse_robot(kMinimal + "contacts: [{segments: {axis: z, from: 0.03, to: 0.15, count: 3}}]\n");
  ASSERT_EQ(r.contacts.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(r.contacts[i].name, "seg" + std::to_string(i));  // default prefix
    EXPECT_NEAR(r.contacts[i].region.from, 0.03 + 0.04 * i, 1e-15);
    EXPECT_NEAR(r.contacts[i].region.to, 0.03 + 0.04 * (i + 1), 1e-15);
  }
  EXPECT_NE(error_of(kMinimal + "contacts: [{segments: {axis: z, from: 0, to: 1, count: 0}}]\n")
                .find("'contacts[0].segments.count' must be >= 1"),
            std::string::npos);
  EXPECT_NE(error_of(kMinimal + "contacts: [{segments: {axis: w, from: 0, to: 1, count: 2}}]\n").find("x, y or z"),
            std::string::npos);
}

TEST(RobotTest, MissingRequiredKey) {
  for (const char* key : {"name", "geometry", "mesh", "material", "fixed"}) {
    std::string s = kMinimal;
    const auto at = s.find(std::string("\n") + key + ":");
    ASSERT_NE(at, std::string::npos);
    s.erase(at + 1, s.find('\n', at + 1) - at);
    EXPECT_NE(error_of(s).find(std::string("missing required key '") + key + "' at top level"), std::string::npos)
        << key << ": " << error_of(s);
  }
  EXPECT_NE(error_of(with("radius: 0.005", "")).find("missing required key 'radius' in 'geometry'"),
            std::string::npos);
  EXPECT_NE(error_of(with("density: 1070", "")).find("missing required key 'density' in 'material'"),
            std::string::npos);
}

TEST(RobotTest, UnknownKeyNamesKeyAndPath) {
  const std::string top = error_of(with("material:", "materail: {}\nmaterial:"));
  EXPECT_NE(top.find("unknown key 'materail' at top level"), std::string::npos) << top;
  const std::string nested = error_of(with("density: 1070", "density: 1070, rayleigh: {mas: 1}"));
  EXPECT_NE(nested.find("unknown key 'mas' in 'material.rayleigh'"), std::string::npos) << nested;
  const std::string region = error_of(with("normal: [0, 0, 2]", "normal: [0, 0, 2], pont: 1"));
  EXPECT_NE(region.find("unknown key 'pont' in 'fixed[0].plane'"), std::string::npos) << region;
}

TEST(RobotTest, DuplicateKey) {
  const std::string top = error_of(kMinimal + "name: other\n");
  EXPECT_NE(top.find("duplicate key 'name' at top level"), std::string::npos) << top;
  const std::string nested = error_of(with("density: 1070", "density: 1070, density: 1"));
  EXPECT_NE(nested.find("duplicate key 'density' in 'material'"), std::string::npos) << nested;
}

TEST(RobotTest, UnknownKeyInFileNamesFile) {
  try {
    load_robot(std::string(PROPRIO_TEST_DATA_DIR) + "/bad_unknown_key.yaml");
    FAIL() << "no error";
  } catch (const RobotFileError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad_unknown_key.yaml: unknown key 'materail' at top level"), std::string::npos) << m;
    EXPECT_NE(m.find("line 4"), std::string::npos) << m;
  }
  EXPECT_THROW(load_robot(std::string(PROPRIO_TEST_DATA_DIR) + "/no_such_file.yaml"), RobotFileError);
}

TEST(RobotTest, MaterialRanges) {
  const std::string incompressible = error_of(with("poisson_ratio: 0.45", "poisson_ratio: 0.5"));
  EXPECT_NE(incompressible.find("poisson_ratio"), std::string::npos) << incompressible;
  EXPECT_NE(incompressible.find("incompressible"), std::string::npos) << incompressible;
  EXPECT_NE(error_of(with("poisson_ratio: 0.45", "poisson_ratio: 0.7")).find("incompressible"), std::string::npos);
  EXPECT_NE(error_of(with("poisson_ratio: 0.45", "poisson_ratio: -1")).find("'material.poisson_ratio' = -1 is outside [-0.5, 0.49]"),
            std::string::npos);
  EXPECT_NE(error_of(with("youngs_modulus: 1.0e5", "youngs_modulus: 0")).find("'material.youngs_modulus' = 0 is outside [10, 1e+12] Pa"),
            std::string::npos);
  EXPECT_NE(error_of(with("youngs_modulus: 1.0e5", "youngs_modulus: -3")).find("'material.youngs_modulus' = -3 is outside"),
            std::string::npos);
  EXPECT_NE(error_of(with("density: 1070", "density: 0")).find("'material.density' = 0 is outside [1, 100000] kg/m^3"), std::string::npos);
  EXPECT_NE(error_of(with("density: 1070", "density: soft")).find("must be a number, got 'soft'"), std::string::npos);
  EXPECT_NE(error_of(with("density: 1070", "density: 1070, rayleigh: {mass: -1}")).find("'material.rayleigh.mass' = -1 is outside [0, 10000] 1/s"),
            std::string::npos);
}

// Issue 24: numbers at which the linear FEM in double precision overflows, locks or answers far
// from the physics without failing are refused by key, with the range (robot.hpp, limits) and the
// reason; the values at the limits are accepted.
TEST(RobotTest, HostileNumbersAreRefusedByKeyWithTheRange) {
  struct Case {
    std::string from, to, message;
  };
  const std::vector<Case> cases = {
      {"poisson_ratio: 0.45", "poisson_ratio: 0.49999999", "'material.poisson_ratio' = 0.49999999 is outside [-0.5, 0.49]: beyond it the displacement elements lock and the model is too stiff"},
      {"poisson_ratio: 0.45", "poisson_ratio: 0.495", "'material.poisson_ratio' = 0.495 is outside [-0.5, 0.49]"},
      {"poisson_ratio: 0.45", "poisson_ratio: -0.999999", "'material.poisson_ratio' = -0.999999 is outside [-0.5, 0.49]"},
      {"poisson_ratio: 0.45", "poisson_ratio: .nan", "'material.poisson_ratio' must be a finite number"},
      {"youngs_modulus: 1.0e5", "youngs_modulus: 1e-300", "'material.youngs_modulus' = 1e-300 is outside [10, 1e+12] Pa: from a soft gel to diamond"},
      {"youngs_modulus: 1.0e5", "youngs_modulus: 1e308", "'material.youngs_modulus' = 1e308 is outside [10, 1e+12] Pa"},
      {"youngs_modulus: 1.0e5", "youngs_modulus: .inf", "'material.youngs_modulus' must be a finite number"},
      {"youngs_modulus: 1.0e5", "youngs_modulus: 1e999", "'material.youngs_modulus' must be a finite number, got '1e999'"},
      {"density: 1070", "density: 1e308", "'material.density' = 1e308 is outside [1, 100000] kg/m^3: from a foam to osmium"},
      {"density: 1070", "density: 1e-300", "'material.density' = 1e-300 is outside [1, 100000] kg/m^3"},
      {"density: 1070", "density: 1070, rayleigh: {stiffness: 1e308}", "'material.rayleigh.stiffness' = 1e308 is outside [0, 1] s"},
      {"density: 1070", "density: 1070, rayleigh: {mass: 1e308}", "'material.rayleigh.mass' = 1e308 is outside [0, 10000] 1/s"},
      {"length: 0.15", "length: 1000", "'geometry.length' = 1000 is outside [0.0001, 10] m: a body dimension must be between 0.1 mm and 10 m (is the file in millimetres?)"},
      {"length: 0.15", "length: 1e-9", "'geometry.length' = 1e-9 is outside [0.0001, 10] m"},
      {"radius: 0.005", "radius: 1e308", "'geometry.radius' = 1e308 is outside [0.0001, 10] m"},
      {"size: 0.004", "size: 1e-300", "'mesh.size' = 1e-300 is outside [0.0001, 10] m"},
      {"size: 0.004", "size: .nan", "'mesh.size' must be a finite number"},
      {"{kind: cylinder, length: 0.15, radius: 0.005}", "{kind: box, size: [0.01, 30, 0.01]}", "'geometry.size[1]' = 30 is outside [0.0001, 10] m"},
      {"{kind: cylinder, length: 0.15, radius: 0.005}", "{kind: pneunet, length: 24, ribs: 2000}", "'geometry.length' = 24 is outside [0.0001, 10] m"},
      {"{kind: cylinder, length: 0.15, radius: 0.005}", "{kind: pneunet, ribs: 2000}", "'geometry.chambers' * 'geometry.ribs' = 4000 is more than 64 ribs in all"},
      {"{kind: cylinder, length: 0.15, radius: 0.005}", "{kind: stl, path: a.stl, scale: 0}", "'geometry.scale' = 0 is outside [1e-06, 1e+06]"},
      {"{kind: cylinder, length: 0.15, radius: 0.005}", "{kind: stl, path: a.stl, scale: .nan}", "'geometry.scale' must be a finite number"},
      {"name: bar", "name: bar\nsimulation: {dt: 10}", "'simulation.dt' = 10 is outside [0, 0.1] s: the PMI step of a soft robot's estimator"},
      {"name: bar", "name: bar\nreduction: {energy: .nan}", "'reduction.energy' must be a finite number"},
      {"name: bar", "name: bar\nreduction: {max_order: 99999999999999999999}", "'reduction.max_order' must be an integer, got '99999999999999999999'"},
      {"name: bar", "name: bar\nsensors: {place: -1}", "'sensors.place' must be >= 1"},
      {"name: bar", "name: bar\nsensors: {imus: [{name: a, at: [0, .nan, 0]}]}", "'sensors.imus[0].at[1]' must be a finite number"},
      {"name: bar", "name: bar\n{a: 1}: 2", "a key at top level must be a plain name, not a list or mapping"},
      {"name: bar", "name: [bar]", "'name' must be a string"},
      {"normal: [0, 0, 2]", "normal: [0, 0, 1e400]", "'fixed[0].plane.normal[2]' must be a finite number, got '1e400'"},
  };
  for (const Case& c : cases) {
    const std::string m = error_of(with(c.from, c.to));
    EXPECT_NE(m.find(c.message), std::string::npos) << c.to << "\n  got: " << m;
    EXPECT_EQ(m.find("robot file: "), 0u) << m;
  }
  // The limits themselves are accepted.
  EXPECT_EQ(error_of(with("poisson_ratio: 0.45", "poisson_ratio: 0.49")), "");
  EXPECT_EQ(error_of(with("poisson_ratio: 0.45", "poisson_ratio: -0.5")), "");
  EXPECT_EQ(error_of(with("youngs_modulus: 1.0e5", "youngs_modulus: 1e12")), "");
  EXPECT_EQ(error_of(with("density: 1070", "density: 1")), "");
  EXPECT_EQ(error_of(with("length: 0.15", "length: 10")), "");
}

TEST(RobotTest, AFolderIsNotARobotFile) {
  const std::string m = error_message([] { load_robot(PROPRIO_TEST_DATA_DIR); });
  EXPECT_EQ(m, std::string(PROPRIO_TEST_DATA_DIR) + ": is a folder, not a robot file");
}

TEST(RobotTest, OtherRanges) {
  EXPECT_NE(error_of(with("element: tet10", "element: hex8")).find("'mesh.element' must be tet4 or tet10, got 'hex8'"),
            std::string::npos);
  EXPECT_NE(error_of(with("size: 0.004", "size: 0")).find("'mesh.size' = 0 is outside [0.0001, 10] m"), std::string::npos);
  EXPECT_NE(error_of(kMinimal + "simulation: {dt: 0}\n").find("'simulation.dt' must be > 0"), std::string::npos);
  EXPECT_NE(error_of(kMinimal + "reduction: {energy: 1.5}\n").find("'reduction.energy' must be in (0, 1]"),
            std::string::npos);
  EXPECT_NE(error_of(kMinimal + "reduction: {energy: 0}\n").find("'reduction.energy' must be in (0, 1]"),
            std::string::npos);
  EXPECT_NO_THROW(parse_robot(kMinimal + "reduction: {energy: 1}\n"));
  EXPECT_NE(error_of(kMinimal + "reduction: {max_order: 0}\n").find("'reduction.max_order' must be >= 1"),
            std::string::npos);
  EXPECT_NE(error_of(with("name: bar", "name: 2bar")).find("'name' = '2bar' cannot name the generated code: not a C++ identifier"),
            std::string::npos);
  EXPECT_NE(error_of(with("name: bar", "name: class")).find("'name' = 'class' cannot name the generated code: a C++ keyword"),
            std::string::npos);
  EXPECT_NE(error_of(with("kind: cylinder", "kind: sphere")).find("'geometry.kind' must be one of"),
            std::string::npos);
  EXPECT_NE(error_of(with("fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 2]}}]", "fixed: []"))
                .find("'fixed' must list at least one region"),
            std::string::npos);
  EXPECT_NE(error_of(with("normal: [0, 0, 2]", "normal: [0, 0]")).find("list of 3 numbers"), std::string::npos);
  EXPECT_NE(error_of(with("normal: [0, 0, 2]", "normal: [0, 0, 0]")).find("must be non-zero"), std::string::npos);
  EXPECT_NE(error_of("name: [unclosed").find("not valid YAML"), std::string::npos);
  EXPECT_NE(error_of(kMinimal + "gravity: [0, 0]\n").find("'gravity' must be a list of 3 numbers"), std::string::npos);
  EXPECT_NE(error_of(kMinimal + "gravity: [0, 0, 0]\n").find("'gravity' must be a non-zero vector"), std::string::npos);
  EXPECT_NE(error_of(kMinimal + "gravity: [0, 0, -9810]\n").find("of at most 1000 m/s^2"), std::string::npos);
  EXPECT_FALSE(parse_robot(kMinimal).gravity.has_value());
  EXPECT_EQ(*parse_robot(kMinimal + "gravity: [0, -9.81, 0]\n").gravity, Eigen::Vector3d(0, -9.81, 0));
}

TEST(RobotTest, RegionNeedsExactlyOneKind) {
  EXPECT_NE(error_of(with("fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 2]}}]",
                          "fixed: [{group: a, band: {axis: z, from: 0, to: 1}}]"))
                .find("exactly one of"),
            std::string::npos);
  EXPECT_NE(error_of(with("fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 2]}}]", "fixed: [{tolerance: 1}]"))
                .find("exactly one of"),
            std::string::npos);
  EXPECT_NE(error_of(with("fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 2]}}]",
                          "fixed: [{box: {min: [1, 0, 0], max: [0, 1, 1]}}]"))
                .find("'max' must be >= 'min'"),
            std::string::npos);
}

TEST(RobotTest, DuplicateNames) {
  const std::string c = error_of(kMinimal +
                                 "contacts:\n  - {name: seg1, region: {group: g}}\n"
                                 "  - {segments: {axis: z, from: 0, to: 0.15, count: 3}}\n");
  EXPECT_NE(c.find("duplicate contact name 'seg1'"), std::string::npos) << c;
  const std::string a = error_of(kMinimal + "actuation: [{name: c, surface: g0}, {name: c, surface: g1}]\n");
  EXPECT_NE(a.find("duplicate chamber name 'c'"), std::string::npos) << a;
}

TEST(RobotTest, PneuNetParametersChecked) {
  const std::string base = with("kind: cylinder, length: 0.15, radius: 0.005", "kind: pneunet");
  const RobotSpec r = parse_robot(base);
  EXPECT_DOUBLE_EQ(r.geometry.pneunet.length, PneuNetParams{}.length);  // defaults
  const auto bad = [&](const std::string& extra) {
    std::string s = base;
    s.replace(s.find("kind: pneunet"), 13, "kind: pneunet, " + extra);
    return error_of(s);
  };
  EXPECT_NE(bad("wall: 0.01").find("2 * wall"), std::string::npos);
  EXPECT_NE(bad("base_thickness: 0.013").find("base_thickness + wall"), std::string::npos);
  EXPECT_NE(bad("chambers: 20").find("must be longer than 3 * wall"), std::string::npos);
  EXPECT_NE(bad("chambers: 20, ribs: 1").find("must be longer than 2 * wall"), std::string::npos);
  EXPECT_NE(bad("channel_width: 0.013").find("channel_width (0.013) must be <= width - 2 * wall"), std::string::npos);
  EXPECT_NE(bad("channel_height: 0.008").find("base_thickness + channel_height + wall"), std::string::npos);
  EXPECT_EQ(bad("channel_height: 0.008, ribs: 1"), "");  // no channel without several ribs
  EXPECT_NE(bad("ribs: 0").find("'geometry.ribs' must be >= 1"), std::string::npos);
  EXPECT_NE(bad("chambers: 0").find("'geometry.chambers' must be >= 1"), std::string::npos);
  EXPECT_NE(bad("rib: 3").find("unknown key 'rib' in 'geometry'"), std::string::npos);
  const RobotSpec custom = parse_robot(with("kind: cylinder, length: 0.15, radius: 0.005",
                                            "kind: pneunet, length: 0.1, width: 0.02, height: 0.015, base_thickness: 0.003, "
                                            "wall: 0.0015, gap: 0.001, chambers: 3, ribs: 4, channel_width: 0.005, "
                                            "channel_height: 0.0025"));
  const PneuNetParams& q = custom.geometry.pneunet;
  EXPECT_DOUBLE_EQ(q.length, 0.1);
  EXPECT_DOUBLE_EQ(q.width, 0.02);
  EXPECT_DOUBLE_EQ(q.height, 0.015);
  EXPECT_DOUBLE_EQ(q.base_thickness, 0.003);
  EXPECT_DOUBLE_EQ(q.wall, 0.0015);
  EXPECT_DOUBLE_EQ(q.gap, 0.001);
  EXPECT_EQ(q.chambers, 3);
  EXPECT_EQ(q.ribs, 4);
  EXPECT_DOUBLE_EQ(q.channel_width, 0.005);
  EXPECT_DOUBLE_EQ(q.channel_height, 0.0025);
}

TEST(RobotTest, PathsResolveAgainstRobotFolder) {
  const RobotSpec r = parse_robot(with("kind: cylinder, length: 0.15, radius: 0.005", "kind: stl, path: part.stl, scale: 0.001"),
                                  "/some/dir");
  EXPECT_EQ(r.geometry.kind, Geometry::Kind::stl);
  EXPECT_EQ(r.geometry.path, std::filesystem::path("/some/dir/part.stl"));
  EXPECT_DOUBLE_EQ(r.geometry.scale, 1e-3);
  // A .msh file carries its own mesh: mesh.size is optional there.
  std::string msh = with("kind: cylinder, length: 0.15, radius: 0.005", "kind: msh, path: /abs/a.msh");
  msh.replace(msh.find(", size: 0.004"), 13, "");
  const RobotSpec m = parse_robot(msh);
  EXPECT_EQ(m.geometry.path, std::filesystem::path("/abs/a.msh"));
  EXPECT_NE(error_of(with("element: tet10, size: 0.004", "element: tet10")).find("missing required key 'size' in 'mesh'"),
            std::string::npos);
}
