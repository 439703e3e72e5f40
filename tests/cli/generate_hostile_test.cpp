// `proprio generate` on hostile input (issue 24): text that would leave its comment or string
// literal, names that would clash with generated code, options that would switch the check off,
// and output folders holding an earlier run's files. Each case asserts the exact outcome: a
// non-zero exit with a message naming the problem, or headers that are right and compile. The
// program runs in this process (run_in_process.hpp) on a robot of 162 dof.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "run_in_process.hpp"
#include "support/scratch_files.hpp"

namespace {

namespace fs = std::filesystem;

using proprio::test::Result;
using proprio::test::run_argv;

Result proprio(const std::vector<std::string>& args) { return proprio::test::run_proprio(args); }

using proprio::test::ScratchFolder;
using proprio::test::read_text;

// A coarse 10 x 10 x 40 mm cantilever (two IMUs: r = 6 observable) with the given contact cases
// (at most five), each a 6 mm band along z.
std::string robot_text(const std::string& robot, const std::vector<std::string>& cases) {
  std::ostringstream s;
  s << "name: " << robot << R"(
geometry: {kind: box, size: [0.01, 0.01, 0.04]}
mesh: {element: tet4, size: 0.005}
material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000, rayleigh: {mass: 2.0, stiffness: 0.001}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
sensors: {imus: [{name: imu_0, at: [0.005, 0.01, 0.02]}, {name: _imu, at: [0.0, 0.005, 0.04]}]}
reduction: {energy: 1.0, max_order: 6}
contacts:
)";
  for (std::size_t i = 0; i < cases.size(); ++i)
    s << "  - {name: " << cases[i] << ", region: {band: {axis: z, from: " << 0.01 + 0.006 * static_cast<double>(i)
      << ", to: " << 0.016 + 0.006 * static_cast<double>(i) << "}}}\n";
  return s.str();
}

using proprio::test::write_file;

// The headers of an adversarial but valid robot: a file name with a newline and a directive, a
// quote, a backslash, a trigraph and non-ASCII bytes, in a folder with spaces and quotes; case and
// IMU names one character away from a clash. `generate` succeeds, every header compiles (with
// trigraphs on, which would turn "??=" into a '#') and info::source_file holds the name's exact
// bytes; `--check` calls the folder current.
TEST(GenerateHostile, AdversarialButValidRobotGivesHeadersThatCompile) {
  const ScratchFolder dir("proprio_generate_hostile_adversarial");
  const std::string file_name = "odd \"name\" \\ ?\?= \xc3\xa9\n#error injected.yaml";
  const std::vector<std::string> cases = {"tip", "tip_sensor", "r0", "models2", "Info"};
  const fs::path robot = write_file(dir / "in 'a' folder" / file_name, robot_text("arm_r", cases));
  const fs::path out = dir / "out";
  const Result g = proprio({"generate", robot.string(), "--out", out.string(), "--instantiate", "*:AugmentedKalman"});
  ASSERT_EQ(g.exit_code, 0) << g.out;

  const fs::path folder = out / "proprio/robots/arm_r";
  for (const auto& entry : fs::recursive_directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    std::istringstream lines(read_text(entry.path()));
    for (std::string line; std::getline(lines, line);)
      if (line.rfind('#', 0) == 0) {
        EXPECT_TRUE(line == "#pragma once" || line.rfind("#include ", 0) == 0) << entry.path() << ": " << line;
      }
  }
  std::string tu = "#include \"proprio/robots/arm_r/arm_r.hpp\"\n#include \"proprio/robots/arm_r/estimators.hpp\"\n"
                   "#include \"proprio/robots/arm_r/full/mesh.hpp\"\n";
  for (const std::string& c : cases) tu += "#include \"proprio/robots/arm_r/full/" + c + ".hpp\"\n";
  tu += R"TU(
#include <tuple>
#include <type_traits>
namespace arm = proprio::robots::arm_r;
constexpr bool same(const char* a, const char* b) { return *a == *b && (*a == 0 || same(a + 1, b + 1)); }
static_assert(same(arm::info::source_file, "odd \"name\" \\ \?\?= \303\251\n#error injected.yaml"), "source_file");
static_assert(same(arm::info::imu_names[1], "_imu"), "imu name");
static_assert(std::tuple_size<arm::cases::models>::value == 5, "five cases");
static_assert(std::is_same<arm::tip_sensor_sensors::model, arm::tip_sensor>::value, "sensor set of tip_sensor");
static_assert(arm::Info::r == arm::full::Info::r, "full shape of Info");
using estimator = arm::models2_augmented_kalman;
int main() { return 0; }
)TU";
  const fs::path source = write_file(dir / "all_headers.cpp", tu);
  const Result c = run_argv({"/bin/sh", "-c",
                             std::string(PROPRIO_CXX) + " -std=c++17 -trigraphs -fsyntax-only -Wall -Wextra -Wpedantic -Werror -I'" +
                                 out.string() + "' " + PROPRIO_HEADER_FLAGS + " '" + source.string() + "'"});
  EXPECT_EQ(c.exit_code, 0) << c.out;

  const Result check = proprio({"generate", robot.string(), "--out", out.string(), "--instantiate", "*:AugmentedKalman", "--check"});
  EXPECT_EQ(check.exit_code, 0) << check.out;
  EXPECT_NE(check.out.find(" are current"), std::string::npos) << check.out;
}

// Refused before any work and before anything is written, naming the key or option, the value and
// why: a name that would clash with generated code (exit 1, the robot-file error), or a numeric
// option that is not finite and in range (CLI11's validation error, exit 105), such as
// --tolerance nan, which would accept any header, or a negative tolerance, which would reject
// identical ones.
struct Refusal {
  std::vector<std::string> cases;
  std::vector<std::string> options;
  int exit_code;
  std::string message;
};
// The case's name in ctest (gtest_discover_tests names a case by its printed parameter): its
// contact cases and options.
void PrintTo(const Refusal& r, std::ostream* os) {
  *os << "cases";
  for (const std::string& c : r.cases) *os << " " << c;
  for (const std::string& o : r.options) *os << " " << o;
}
class GenerateRefuses : public ::testing::TestWithParam<Refusal> {};

TEST_P(GenerateRefuses, NamingTheProblemAndWritingNothing) {
  const Refusal& c = GetParam();
  const ScratchFolder dir("proprio_generate_hostile_refused");
  std::vector<std::string> args = {"generate", write_file(dir / "arm.yaml", robot_text("arm", c.cases)).string(), "--out",
                                   (dir / "out").string()};
  args.insert(args.end(), c.options.begin(), c.options.end());
  const Result r = proprio(args);
  EXPECT_EQ(r.exit_code, c.exit_code) << r.out;
  EXPECT_NE(r.out.find(c.message), std::string::npos) << "expected '" << c.message << "' in:\n" << r.out;
  EXPECT_FALSE(fs::exists(dir / "out")) << r.out;
}

INSTANTIATE_TEST_SUITE_P(
    GenerateHostile, GenerateRefuses,
    ::testing::Values(
        Refusal{{"tip", "arm"}, {}, 1, "arm.yaml: contact case 'arm' at 'contacts[1].name' cannot name generated code: it is the robot's name"},
        Refusal{{"r", "tip"}, {}, 1, "contact case 'r' at 'contacts[0].name' cannot name generated code: the generated code declares or uses 'r' itself"},
        Refusal{{"tip", "models"}, {}, 1, "contact case 'models' at 'contacts[1].name' cannot name generated code: the generated code declares or uses 'models'"},
        Refusal{{"tip", "tip_sensors"}, {}, 1, "contact case 'tip_sensors' at 'contacts[1].name' cannot name generated code: case 'tip' generates a type of that name"},
        Refusal{{"tip"}, {"--check", "--tolerance", "nan"}, 105, "--tolerance: must be a finite number >= 0, got 'nan'"},
        Refusal{{"tip"}, {"--check", "--tolerance", "-1e-9"}, 105, "--tolerance: must be a finite number >= 0, got '-1e-9'"},
        Refusal{{"tip"}, {"--check", "--tolerance", "inf"}, 105, "--tolerance: must be a finite number >= 0, got 'inf'"},
        Refusal{{"tip"}, {"--check", "--tolerance", "1e-9x"}, 105, "--tolerance: expected a finite number >= 0, got '1e-9x'"},
        Refusal{{"tip"}, {"--lambda", "nan"}, 105, "--lambda: must be a finite number >= 0, got 'nan'"},
        Refusal{{"tip"}, {"--lambda", "-1"}, 105, "--lambda: must be a finite number >= 0, got '-1'"},
        Refusal{{"tip"}, {"--ritz-tolerance", "0"}, 105, "--ritz-tolerance: must be a finite number > 0, got '0'"},
        Refusal{{"tip"}, {"--ritz-tolerance=-inf"}, 105, "--ritz-tolerance: must be a finite number > 0, got '-inf'"}));

// --check: a zero tolerance accepts identical headers and a tampered number fails at any finite
// tolerance.
TEST(GenerateHostile, CheckToleranceZeroAcceptsIdenticalHeadersAndATamperedOneFails) {
  const ScratchFolder dir("proprio_generate_hostile_tolerance");
  const fs::path robot = write_file(dir / "arm.yaml", robot_text("arm", {"tip"}));
  const std::string out = (dir / "out").string();
  ASSERT_EQ(proprio({"generate", robot.string(), "--out", out, "--no-full"}).exit_code, 0);
  const Result same = proprio({"generate", robot.string(), "--out", out, "--no-full", "--check", "--tolerance", "0"});
  EXPECT_EQ(same.exit_code, 0) << same.out;
  const fs::path tip = dir / "out/proprio/robots/arm/tip.hpp";
  std::string text = read_text(tip);
  const std::size_t at = text.find("static constexpr double dt = 0.001;");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 35, "static constexpr double dt = 0.0011;");
  write_file(tip, text);
  const Result tampered = proprio({"generate", robot.string(), "--out", out, "--no-full", "--check", "--tolerance", "1e-3"});
  EXPECT_EQ(tampered.exit_code, 1) << tampered.out;
  EXPECT_NE(tampered.out.find("tip.hpp: differs"), std::string::npos) << tampered.out;
}

// Regenerating with fewer cases: --check reports the old case's headers, generate removes them
// (naming them) and the folder is then current; no staging folder is left behind.
TEST(GenerateHostile, StaleHeadersOfARemovedCaseAreReportedThenRemoved) {
  const ScratchFolder dir("proprio_generate_hostile_stale");
  const std::string out = (dir / "out").string();
  const fs::path folder = dir / "out/proprio/robots/arm";
  const fs::path robot = write_file(dir / "arm.yaml", robot_text("arm", {"mid", "tip"}));
  ASSERT_EQ(proprio({"generate", robot.string(), "--out", out}).exit_code, 0);
  ASSERT_TRUE(fs::exists(folder / "mid.hpp"));
  write_file(robot, robot_text("arm", {"tip"}));

  const Result check = proprio({"generate", robot.string(), "--out", out, "--check"});
  EXPECT_EQ(check.exit_code, 1) << check.out;
  EXPECT_NE(check.out.find((folder / "mid.hpp").string() + ": not written by this generation"), std::string::npos) << check.out;
  EXPECT_NE(check.out.find((folder / "full/mid.hpp").string() + ": not written by this generation"), std::string::npos)
      << check.out;

  const Result again = proprio({"generate", robot.string(), "--out", out});
  EXPECT_EQ(again.exit_code, 0) << again.out;
  EXPECT_NE(again.out.find("removed " + (folder / "mid.hpp").string()), std::string::npos) << again.out;
  EXPECT_FALSE(fs::exists(folder / "mid.hpp"));
  EXPECT_FALSE(fs::exists(folder / "full/mid.hpp"));
  EXPECT_TRUE(fs::exists(folder / "tip.hpp"));
  EXPECT_EQ(read_text(folder / "cases.hpp").find("mid.hpp"), std::string::npos);
  for (const auto& entry : fs::directory_iterator(folder.parent_path()))
    EXPECT_EQ(entry.path().filename(), "arm") << "left behind: " << entry.path();
  EXPECT_EQ(proprio({"generate", robot.string(), "--out", out, "--check"}).exit_code, 0);
}

// A file proprio did not write is never deleted: generate refuses by name and writes nothing, and
// --check reports it.
TEST(GenerateHostile, AForeignFileInTheRobotsFolderIsRefusedByName) {
  const ScratchFolder dir("proprio_generate_hostile_foreign");
  const std::string out = (dir / "out").string();
  const fs::path folder = dir / "out/proprio/robots/arm";
  const fs::path robot = write_file(dir / "arm.yaml", robot_text("arm", {"tip"}));
  ASSERT_EQ(proprio({"generate", robot.string(), "--out", out, "--no-full"}).exit_code, 0);
  write_file(folder / "notes.txt", "mine\n");
  const std::string before = read_text(folder / "tip.hpp");
  write_file(robot, robot_text("arm", {"tip", "mid"}));

  const Result g = proprio({"generate", robot.string(), "--out", out, "--no-full"});
  EXPECT_EQ(g.exit_code, 1) << g.out;
  EXPECT_NE(g.out.find((folder / "notes.txt").string() + "' was not written by proprio generate"), std::string::npos) << g.out;
  EXPECT_EQ(read_text(folder / "notes.txt"), "mine\n");
  EXPECT_EQ(read_text(folder / "tip.hpp"), before);
  EXPECT_FALSE(fs::exists(folder / "mid.hpp"));

  const Result check = proprio({"generate", robot.string(), "--out", out, "--no-full", "--check"});
  EXPECT_EQ(check.exit_code, 1) << check.out;
  EXPECT_NE(check.out.find((folder / "notes.txt").string() + ": not written by this generation"), std::string::npos) << check.out;
}

// Nothing is written through a symbolic link below --out (out/proprio pointing elsewhere), and
// what a killed run left next to the robot's folder (.arm.new-PID of a process that is gone) is
// removed by the next run, while a live process's is left alone.
TEST(GenerateHostile, SymlinkedParentIsRefusedAndLeftoversOfKilledRunsAreRemoved) {
  const ScratchFolder dir("proprio_generate_hostile_symlink");
  const fs::path robot = write_file(dir / "arm.yaml", robot_text("arm", {"tip"}));
  const fs::path elsewhere = dir / "elsewhere";
  fs::create_directories(elsewhere);
  fs::create_directories(dir / "linked");
  fs::create_directory_symlink(elsewhere, dir / "linked/proprio");
  const Result g = proprio({"generate", robot.string(), "--out", (dir / "linked").string(), "--no-full"});
  EXPECT_EQ(g.exit_code, 1) << g.out;
  EXPECT_NE(g.out.find("'" + (dir / "linked/proprio").string() + "' is a symbolic link: generate writes only inside '" +
                       (dir / "linked").string() + "' itself; nothing was written"),
            std::string::npos)
      << g.out;
  EXPECT_TRUE(fs::is_empty(elsewhere));

  const fs::path robots = dir / "out/proprio/robots";
  // live: the test's parent, which runs while the test does (the generator runs in the test's own process)
  const fs::path dead = robots / ".arm.new-999999999", live = robots / (".arm.new-" + std::to_string(::getppid()));
  write_file(dead / "arm.hpp", "// half written\n");
  write_file(live / "arm.hpp", "// another run's, still going\n");
  write_file(robots / ".arm.old-999999998" / "arm.hpp", "// parked\n");
  ASSERT_EQ(proprio({"generate", robot.string(), "--out", (dir / "out").string(), "--no-full"}).exit_code, 0);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_FALSE(fs::exists(robots / ".arm.old-999999998"));
  EXPECT_TRUE(fs::exists(live / "arm.hpp"));
  EXPECT_TRUE(fs::exists(robots / "arm/arm.hpp"));
}

}  // namespace
