// Names that become C++ (names.hpp, docs/robot-file.md "Names"): the parser refuses a clash with
// the key, the value and the reason; generate() and emit_headers() refuse what a robot built in
// code would emit; the list of generated names covers every identifier the emitter writes.
#include "proprio/codegen/names.hpp"

#include <gtest/gtest.h>

#include <cctype>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "proprio/codegen/emit.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/robot.hpp"

namespace {

using namespace proprio::codegen;

// Two contact cases and two IMUs (r = 6 observable), coarse enough to generate in a second.
std::string robot_yaml(const std::string& robot, const std::string& first, const std::string& second) {
  return "name: " + robot + R"(
geometry: {kind: box, size: [0.01, 0.01, 0.08]}
mesh: {element: tet4, size: 0.004}
material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000, rayleigh: {mass: 2.0, stiffness: 0.001}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
contacts:
  - {name: )" + first + R"(, region: {band: {axis: z, from: 0.035, to: 0.045}}}
  - {name: )" + second + R"(, region: {plane: {point: [0, 0, 0.08], normal: [0, 0, 1]}}}
sensors: {imus: [{name: a, at: [0.005, 0.01, 0.04]}, {name: b, at: [0.0, 0.005, 0.08]}]}
reduction: {energy: 1.0, max_order: 6}
)";
}

std::string parse_error(const std::string& yaml) {
  try {
    (void)parse_robot(yaml);
  } catch (const RobotFileError& e) {
    return e.what();
  }
  return "";
}

struct Refused {
  std::string robot, first, second;
  std::string message;  // the key, the value and the reason
};

class NamesRefused : public ::testing::TestWithParam<Refused> {};

TEST_P(NamesRefused, ByKeyValueAndReason) {
  const Refused& c = GetParam();
  const std::string e = parse_error(robot_yaml(c.robot, c.first, c.second));
  EXPECT_NE(e.find(c.message), std::string::npos) << "expected '" << c.message << "' in: " << e;
  EXPECT_NE(e.find("docs/robot-file.md"), std::string::npos) << e;
}

INSTANTIATE_TEST_SUITE_P(
    Names, NamesRefused,
    ::testing::Values(
        Refused{"arm", "mid", "arm", "contact case 'arm' at 'contacts[1].name' cannot name generated code: it is the robot's name"},
        Refused{"arm", "r", "tip", "contact case 'r' at 'contacts[0].name' cannot name generated code: the generated code declares or uses 'r'"},
        Refused{"arm", "mid", "models", "contact case 'models' at 'contacts[1].name'"},
        Refused{"arm", "info", "tip", "contact case 'info' at 'contacts[0].name'"},
        Refused{"arm", "mid", "estimators", "contact case 'estimators' at 'contacts[1].name'"},
        Refused{"arm", "U1", "tip", "contact case 'U1' at 'contacts[0].name'"},
        Refused{"arm", "lambda", "tip", "contact case 'lambda' at 'contacts[0].name'"},
        Refused{"arm", "tip_sensors", "tip", "contact case 'tip_sensors' at 'contacts[0].name' cannot name generated code: case 'tip' generates a type of that name"},
        Refused{"arm", "tip", "tip_augmented_kalman", "case 'tip' generates a type of that name (tip_augmented_kalman)"},
        Refused{"arm", "mid", "EOF", "contact case 'EOF' at 'contacts[1].name' cannot name generated code: a name without a lower-case letter may be a macro"},
        Refused{"arm", "mid", "linux", "contact case 'linux' at 'contacts[1].name' cannot name generated code: a macro"},
        Refused{"arm", "mid", "final", "contact name 'final' at 'contacts[1]' must be a C++ identifier: a C++ keyword"},
        Refused{"arm", "mid", "_Tip", "reserved for the C++ implementation"},
        Refused{"arm", "mid", "tip_", "contact case 'tip_' at 'contacts[1].name' cannot name generated code: it ends with _"},
        Refused{"std", "mid", "tip", "'name' = 'std' cannot name the generated code: the generated code uses 'std' itself"},
        Refused{"cases", "mid", "tip", "'name' = 'cases' cannot name the generated code"},
        Refused{"EIGEN_ARM", "mid", "tip", "'name' = 'EIGEN_ARM' cannot name the generated code: a name without a lower-case letter"}));

TEST(Names, SegmentsPrefixIsNamedWhenItsCasesClash) {
  std::string yaml = robot_yaml("arm", "mid", "tip");
  yaml.replace(yaml.find("  - {name: mid"), 0, "  - {segments: {axis: z, from: 0, to: 0.08, count: 2, prefix: U}}\n");
  const std::string e = parse_error(yaml);  // U0, U1: U1 is full::<case>'s member
  EXPECT_NE(e.find("'contacts[0].segments.prefix'"), std::string::npos) << e;
}

TEST(Names, NamesCloseToAClashAreAccepted) {
  for (const auto& [first, second] : std::vector<std::pair<std::string, std::string>>{
           {"r0", "models2"}, {"tip_sensor", "tip"}, {"Info", "sensors_tip"}, {"arm2", "full2"}, {"tip", "tip_sensors2"}}) {
    EXPECT_EQ(parse_error(robot_yaml("arm", first, second)), "") << first << ", " << second;
    EXPECT_EQ(case_name_problem(first, "arm", {first, second}), "") << first;
  }
  EXPECT_EQ(case_name_problem(std::string(200, 'a'), "arm", {std::string(200, 'a')}), "");
  EXPECT_NE(case_name_problem(std::string(201, 'a'), "arm", {std::string(201, 'a')}).find("longer than 200 characters"),
            std::string::npos);
  EXPECT_EQ(robot_name_problem("robots_"), "");
  EXPECT_EQ(robot_name_problem("r"), "");  // a namespace may share a member's name
}

struct Generated {
  RobotSpec robot;
  GeneratedRobot g;
};

const Generated& generated() {
  static const Generated x = [] {
    Generated out;
    const std::string yaml = robot_yaml("arm", "mid", "tip");
    out.robot = parse_robot(yaml);
    out.g = generate(out.robot, assemble(out.robot, make_mesh(out.robot)), yaml);
    return out;
  }();
  return x;
}

TEST(Names, GenerateRefusesARobotBuiltInCodeBeforeAnyWork) {
  RobotSpec robot = parse_robot(robot_yaml("arm", "mid", "tip"));
  robot.contacts[0].name = "arm";
  try {
    (void)generate(robot, FemModel{}, "");  // an empty model: refused before it is looked at
    FAIL() << "a case named like the robot was accepted";
  } catch (const GenerateError& e) {
    EXPECT_NE(std::string(e.what()).find("contact case 'arm' cannot name generated C++ code: it is the robot's name"),
              std::string::npos)
        << e.what();
  }
}

TEST(Names, EmitRefusesAGeneratedRobotWithAClash) {
  GeneratedRobot g = generated().g;
  g.cases[1].model.name = "mid_sensors";
  EXPECT_THROW((void)emit_headers(g, false), GenerateError);
  g = generated().g;
  g.robot.name = "proprio";
  EXPECT_THROW((void)emit_headers(g, false), GenerateError);
  g = generated().g;
  g.cases[0].model.name = "mid\n#error x";
  EXPECT_THROW((void)emit_estimators(g, {{"*", "AugmentedKalman"}}), GenerateError);
}

// Every identifier the emitter writes as code (comments, string literals and preprocessor lines
// left out) is a keyword, a name derived from the robot's or a case's, or in generated_names():
// a case called like any of them is refused, so none can clash.
TEST(Names, GeneratedNamesCoverEveryIdentifierTheEmitterWrites) {
  const GeneratedRobot& g = generated().g;
  std::vector<EmittedFile> files = emit_headers(g, true);
  for (const EmittedFile& f : emit_estimators(g, {{"*", "AugmentedKalman"}, {"*", "SteadyStateKalman"},
                                                  {"*", "StaticLeastSquares"}, {"*", "MomentumObserver"}}))
    files.push_back(f);
  std::set<std::string> derived = {g.robot.name};
  for (const GeneratedCase& c : g.cases) {
    derived.insert(c.model.name);
    for (const std::string& suffix : case_suffixes()) derived.insert(c.model.name + suffix);
    derived.insert(c.model.name + "_U1");  // full::detail's arrays
    derived.insert(c.model.name + "_Phi");
  }
  const std::set<std::string> listed(generated_names().begin(), generated_names().end());
  const std::regex transfer_array("transfer_[0-9]+_[0-9]+");  // detail::, never a case's namespace
  std::set<std::string> unlisted;
  for (const EmittedFile& f : files) {
    std::istringstream lines(f.text);
    std::string line;
    while (std::getline(lines, line)) {
      if (line.rfind('#', 0) == 0) continue;
      for (std::size_t i = 0; i < line.size();) {
        const char c = line[i];
        if (c == '/' && i + 1 < line.size() && line[i + 1] == '/') break;
        if (c == '"') {
          for (++i; i < line.size() && line[i] != '"'; ++i)
            if (line[i] == '\\') ++i;
          ++i;
          continue;
        }
        if (std::isdigit(static_cast<unsigned char>(c))) {  // a number, exponent included
          for (++i; i < line.size() && (std::isalnum(static_cast<unsigned char>(line[i])) || line[i] == '.' ||
                                        ((line[i] == '-' || line[i] == '+') && (line[i - 1] == 'e' || line[i - 1] == 'E')));)
            ++i;
          continue;
        }
        if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
          std::size_t j = i;
          while (j < line.size() && (std::isalnum(static_cast<unsigned char>(line[j])) || line[j] == '_')) ++j;
          const std::string id = line.substr(i, j - i);
          const bool keyword = identifier_problem(id) == "a C++ keyword";
          if (!keyword && !derived.count(id) && !listed.count(id) && !std::regex_match(id, transfer_array))
            unlisted.insert(id + " (" + f.path.generic_string() + ")");
          i = j;
          continue;
        }
        ++i;
      }
    }
  }
  std::string list;
  for (const std::string& id : unlisted) list += " " + id;
  EXPECT_TRUE(unlisted.empty()) << "identifiers the emitter writes that names.cpp's generated_names() does not list:" << list;
}

}  // namespace
