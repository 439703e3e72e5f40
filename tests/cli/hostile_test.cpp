// Every sub-command of `proprio` on hostile input (issue 24): each case asserts the exact outcome,
// a non-zero exit status with the message naming the option, key or file and what is allowed, or
// a correct answer. The program runs in this process (proprio::cli::run(), what main() calls):
// options are refused while the command line is parsed, before any model is built, and the cases
// that need a model use one tiny robot.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "run_in_process.hpp"
#include "support/scratch_files.hpp"

namespace {

namespace fs = std::filesystem;

using proprio::test::Result;
using proprio::test::run_proprio;
using proprio::test::ScratchFolder;

using proprio::test::write_file;

// A 10 x 10 x 40 mm cantilever of a few dozen tet4: a model in a fraction of a second.
const std::string kTiny = R"(name: tiny
geometry: {kind: box, size: [0.01, 0.01, 0.04]}
mesh: {element: tet4, size: 0.005}
material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000, rayleigh: {mass: 2.0, stiffness: 0.001}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
contacts: [{name: tip, region: {plane: {point: [0, 0, 0.04], normal: [0, 0, 1]}}}]
sensors: {imus: [{name: imu, at: [0.005, 0.01, 0.03]}]}
reduction: {energy: 1.0, max_order: 4}
)";

struct Case {
  std::vector<std::string> args;
  std::string message;  ///< the start of the first line of the output
};

void expect_refused(const std::vector<Case>& cases, int exit_code) {
  for (const Case& c : cases) {
    const Result r = run_proprio(c.args);
    std::string line;
    for (const auto& a : c.args) line += a + " ";
    EXPECT_EQ(r.exit_code, exit_code) << line << "\n" << r.out;
    EXPECT_EQ(r.out.rfind(c.message, 0), 0u) << line << "\n  got: " << r.out;
  }
}

}  // namespace

// One set of rules for every numeric option (cli.hpp: finite_number, whole_number): NaN,
// infinities, negative seeds and counts, fractions for integers and values beyond 64 bits are
// refused by option, with what is allowed, before any work (CLI11's exit status 105; the robot
// file is never read).
TEST(CliHostile, NumericOptionsOfEverySubCommand) {
  const std::string r = "robot.yaml";  // never read: the options are refused first
  const std::vector<std::string> sim = {"simulate", r, "--out", "o"};
  const auto with = [](std::vector<std::string> base, std::vector<std::string> more) {
    base.insert(base.end(), more.begin(), more.end());
    return base;
  };
  const std::vector<Case> cases = {
      {with(sim, {"--duration", "nan"}), "--duration: must be a finite number > 0, got 'nan'"},
      {with(sim, {"--duration", "inf"}), "--duration: must be a finite number > 0, got 'inf'"},
      {with(sim, {"--duration", "-1"}), "--duration: must be a finite number > 0, got '-1'"},
      {with(sim, {"--duration", "0"}), "--duration: must be a finite number > 0, got '0'"},
      {with(sim, {"--duration", "1e400"}), "--duration: expected a finite number > 0, got '1e400'"},
      {with(sim, {"--duration", "1s"}), "--duration: expected a finite number > 0, got '1s'"},
      {with(sim, {"--duration", ""}), "--duration: expected a finite number > 0, got ''"},
      {with(sim, {"--seed", "-1"}), "--seed: must be a whole number >= 0, got '-1'"},
      {with(sim, {"--seed", "1.5"}), "--seed: expected a whole number >= 0, got '1.5'"},
      {with(sim, {"--seed", "1e3"}), "--seed: expected a whole number >= 0, got '1e3'"},
      {with(sim, {"--seed", "99999999999999999999"}), "--seed: must be a whole number >= 0, got '99999999999999999999'"},
      {with(sim, {"--seed", "abc"}), "--seed: expected a whole number >= 0, got 'abc'"},
      {with(sim, {"--force-rms", "-1"}), "--force-rms: must be a finite number >= 0, got '-1'"},
      {with(sim, {"--force-rms", "nan"}), "--force-rms: must be a finite number >= 0, got 'nan'"},
      {with(sim, {"--force-cutoff", "0"}), "--force-cutoff: must be a finite number > 0, got '0'"},
      {with(sim, {"--force-cutoff", "-inf"}), "--force-cutoff: must be a finite number > 0, got '-inf'"},
      {with(sim, {"--force-highpass", "0"}), "--force-highpass: must be a finite number > 0, got '0'"},
      {with(sim, {"--pressure-max", "-5"}), "--pressure-max: must be a finite number >= 0, got '-5'"},
      {with(sim, {"--pressure-max", "inf"}), "--pressure-max: must be a finite number >= 0, got 'inf'"},
      {with(sim, {"--pressure-cutoff", "nan"}), "--pressure-cutoff: must be a finite number > 0, got 'nan'"},
      {with(sim, {"--move-contact", "-0.1"}), "--move-contact: must be a finite number >= 0, got '-0.1'"},
      {with(sim, {"--move-contact", "nan"}), "--move-contact: must be a finite number >= 0, got 'nan'"},
      {with(sim, {"--snapshots", "-1"}), "--snapshots: must be a whole number >= 0, got '-1'"},
      {with(sim, {"--snapshots", "2.5"}), "--snapshots: expected a whole number >= 0, got '2.5'"},
      {with(sim, {"--marker-noise", "nan"}), "--marker-noise: must be a finite number >= 0, got 'nan'"},
      {with(sim, {"--marker-noise", "-1e-3"}), "--marker-noise: must be a finite number >= 0, got '-1e-3'"},
      {{"modes", r, "--count", "0"}, "--count: must be a whole number >= 1, got '0'"},
      {{"modes", r, "--count", "-3"}, "--count: must be a whole number >= 1, got '-3'"},
      {{"modes", r, "--count", "nan"}, "--count: expected a whole number >= 1, got 'nan'"},
      {{"modes", r, "--count", "1.5"}, "--count: expected a whole number >= 1, got '1.5'"},
      {{"modes", r, "--count", "99999999999999999999"}, "--count: must be a whole number >= 1, got '99999999999999999999'"},
      {{"place", r, "--count", "0"}, "--count: must be a whole number >= 1, got '0'"},
      {{"place", r, "--count", "inf"}, "--count: expected a whole number >= 1, got 'inf'"},
      {{"place", r, "--count", "2", "--max-candidates", "0"}, "--max-candidates: must be a whole number >= 1, got '0'"},
      {{"place", r, "--count", "2", "--max-candidates", "-7"}, "--max-candidates: must be a whole number >= 1, got '-7'"},
      {{"reduce", r, "--energy", "0"}, "--energy: must be a finite number in (0, 1], got '0'"},
      {{"reduce", r, "--energy", "1.5"}, "--energy: must be a finite number in (0, 1], got '1.5'"},
      {{"reduce", r, "--energy", "nan"}, "--energy: must be a finite number in (0, 1], got 'nan'"},
      {{"reduce", r, "--energy", "-0.1"}, "--energy: must be a finite number in (0, 1], got '-0.1'"},
      {{"reduce", r, "--max-order", "0"}, "--max-order: must be a whole number >= 1, got '0'"},
      {{"reduce", r, "--max-order", "2.5"}, "--max-order: expected a whole number >= 1, got '2.5'"},
      {{"generate", r, "--out", "o", "--tolerance", "nan"}, "--tolerance: must be a finite number >= 0, got 'nan'"},
      {{"generate", r, "--out", "o", "--tolerance", "-1"}, "--tolerance: must be a finite number >= 0, got '-1'"},
      {{"generate", r, "--out", "o", "--lambda", "inf"}, "--lambda: must be a finite number >= 0, got 'inf'"},
      {{"generate", r, "--out", "o", "--ritz-tolerance", "0"}, "--ritz-tolerance: must be a finite number > 0, got '0'"},
      {{"generate", r, "--out", "o", "--ritz-tolerance", "nan"}, "--ritz-tolerance: must be a finite number > 0, got 'nan'"},
      {with(sim, {"--marker-rate", "nan"}), "--marker-rate: must be a finite number >= 0, got 'nan'"},
      {with(sim, {"--marker-rate", "-100"}), "--marker-rate: must be a finite number >= 0, got '-100'"},
      {with(sim, {"--marker-missing", "1"}), "--marker-missing: must be a finite number in [0, 0.9], got '1'"},
      {with(sim, {"--marker-missing", "-0.1"}), "--marker-missing: must be a finite number in [0, 0.9], got '-0.1'"},
      {with(sim, {"--camera", "10,nan"}), "--camera: must be a finite number >= 0, got 'nan'"},
      {with(sim, {"--camera", "10,-0.05"}), "--camera: must be a finite number >= 0, got '-0.05'"},
      {with(sim, {"--pressure-ramp", "20000,0"}), "--pressure-ramp: must be a finite number > 0, got '0'"},
      {with(sim, {"--pressure-ramp", "inf,2"}), "--pressure-ramp: must be a finite number > 0, got 'inf'"},
      {{"identify", r, "--markers", "m", "--marker-sites", "s", "--inputs", "i", "--out", "o", "--marker-noise", "nan"},
       "--marker-noise: must be a finite number >= 0, got 'nan'"},
      {{"identify", r, "--markers", "m", "--marker-sites", "s", "--inputs", "i", "--out", "o", "--holdout", "1"},
       "--holdout: must be a finite number in [0, 0.9], got '1'"},
      {{"identify", r, "--markers", "m", "--marker-sites", "s", "--inputs", "i", "--out", "o", "--identifiable-fraction", "0"},
       "--identifiable-fraction: must be a finite number > 0, got '0'"},
      {{"estimate", r, "--log", "l", "--vtu-frames", "-1"}, "--vtu-frames: must be a whole number >= 0, got '-1'"},
      {{"estimate", r, "--log", "l", "--vtu-frames", "1.5"}, "--vtu-frames: expected a whole number >= 0, got '1.5'"},
      {{"estimate", r, "--log", "l", "--tilt-gain", "-1"}, "--tilt-gain: must be a finite number >= 0, got '-1'"},
      {{"mesh", r, "--mesh-time-limit", "0"}, "--mesh-time-limit: must be a finite number > 0, got '0'"},
      {{"mesh", r, "--mesh-time-limit", "nan"}, "--mesh-time-limit: must be a finite number > 0, got 'nan'"},
      {{"generate", r, "--out", "o", "--mesh-time-limit", "-1"}, "--mesh-time-limit: must be a finite number > 0, got '-1'"},
      {{"estimate", r, "--log", "l", "--mesh-time-limit", "inf"}, "--mesh-time-limit: must be a finite number > 0, got 'inf'"},
      {with(sim, {"--max-time", "0"}), "--max-time: must be a finite number in (0, 1e+09], got '0'"},
      {with(sim, {"--max-time", "nan"}), "--max-time: must be a finite number in (0, 1e+09], got 'nan'"},
      {with(sim, {"--max-memory", "-2"}), "--max-memory: must be a finite number in (0, 1e+06], got '-2'"},
      {with(sim, {"--max-memory", "inf"}), "--max-memory: must be a finite number in (0, 1e+06], got 'inf'"},
  };
  expect_refused(cases, 105);
}

// Robot files that are not robot files, and numbers the model would not survive, through the
// CLI: the error (exit status 1) names the file and the key.
TEST(CliHostile, RobotFilesEveryCommandRefuses) {
  const ScratchFolder dir("proprio_cli_hostile_robot_files");
  const auto robot = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string text = kTiny;
    text.replace(text.find(from), from.size(), to);
    return write_file(dir / name, text).string();
  };
  const std::string folder = (dir / "a_folder.yaml").string();
  fs::create_directories(folder);
  const std::string soft = robot("soft.yaml", "youngs_modulus: 1.0e6", "youngs_modulus: 1e-300");
  const std::string stiff = robot("stiff.yaml", "youngs_modulus: 1.0e6", "youngs_modulus: 1e308");
  const std::string dense = robot("dense.yaml", "density: 1000", "density: 1e308");
  const std::string locking = robot("locking.yaml", "poisson_ratio: 0.3", "poisson_ratio: 0.49999999");
  const std::string slow = robot("slow.yaml", "name: tiny", "name: tiny\nsimulation: {dt: 10}");
  const std::string key = robot("key.yaml", "name: tiny", "name: tiny\n[a, b]: 1");
  const std::string far = robot("far.yaml", "at: [0.005, 0.01, 0.03]", "at: [1000, 0, 0]");
  const std::vector<Case> cases = {
      {{"mesh", folder}, "proprio: error: " + folder + ": is a folder, not a robot file"},
      {{"mesh", (dir / "missing.yaml").string()}, "proprio: error: " + (dir / "missing.yaml").string() + ": cannot open robot file"},
      {{"static", soft, "--probe", "0,0,0"}, "proprio: error: " + soft + ": 'material.youngs_modulus' = 1e-300 is outside [10, 1e+12] Pa"},
      {{"modes", stiff}, "proprio: error: " + stiff + ": 'material.youngs_modulus' = 1e308 is outside [10, 1e+12] Pa"},
      {{"simulate", dense, "--out", (dir / "o").string()}, "proprio: error: " + dense + ": 'material.density' = 1e308 is outside [1, 100000] kg/m^3"},
      {{"reduce", locking}, "proprio: error: " + locking + ": 'material.poisson_ratio' = 0.49999999 is outside [-0.5, 0.49]"},
      {{"export", slow, "--case", "tip", "--out", (dir / "o").string()}, "proprio: error: " + slow + ": 'simulation.dt' = 10 is outside [0, 0.1] s"},
      {{"place", key, "--count", "1"}, "proprio: error: " + key + ": a key at top level must be a plain name, not a list or mapping (line 2)"},
      {{"generate", far, "--out", (dir / "o").string()}, "proprio: error: IMU 'imu' at (1000, 0, 0) is 999.99"},
  };
  expect_refused(cases, 1);
}

// The tiny robot's model under hostile options and inputs: refused with the reason, or answered
// right with a warning when the answer leaves the linear model's range.
TEST(CliHostile, ModelCommandsRefuseOrWarn) {
  const ScratchFolder dir("proprio_cli_hostile_model");
  const std::string tiny = write_file(dir / "tiny.yaml", kTiny).string();
  const std::string out = (dir / "out").string();
  const std::string candidates = write_file(dir / "candidates.txt", "0.005 0.01 0.03\n0 0 5000 # a typo\n").string();
  const std::vector<Case> cases = {
      {{"static", tiny, "--force", "tip=1e308,0,0", "--probe", "0.005,0.005,0.04"},
       "proprio: error: the displacement at the probe is not finite: the loads are beyond what double precision holds"},
      {{"static", tiny, "--force", "tip=nan,0,0", "--probe", "0.005,0.005,0.04"}, "proprio: error: --force tip: values must be finite, got 'nan,0,0'"},
      {{"static", tiny, "--force", "tip=1,0", "--probe", "0.005,0.005,0.04"}, "proprio: error: --force tip: expected three comma-separated numbers x,y,z, got '1,0'"},
      {{"static", tiny, "--force", "tip=1,0,0,0", "--probe", "0.005,0.005,0.04"}, "proprio: error: --force tip: expected three comma-separated numbers x,y,z, got '1,0,0,0'"},
      {{"static", tiny, "--probe", "0,inf,0"}, "proprio: error: --probe: values must be finite, got '0,inf,0'"},
      {{"static", tiny, "--force", "nowhere=1,0,0", "--probe", "0,0,0"}, "proprio: error: no contact case named 'nowhere'; available: 'tip'"},
      {{"static", tiny, "--force", "tip", "--probe", "0,0,0"}, "proprio: error: --force: expected NAME=VALUE, got 'tip'"},
      {{"simulate", tiny, "--out", out, "--duration", "1e5"},
       "proprio: error: simulate: a duration of 1e+05 s at dt = 0.001 s is 1e+08 PMI steps on "},
      {{"simulate", tiny, "--out", out, "--duration", "1", "--force-cutoff", "600"},
       "proprio: error: simulate: the force band limit (--force-cutoff) 600 Hz must be below half the sample rate, 1 / (2 dt) = 500 Hz, with dt = 0.001 s"},
      {{"simulate", tiny, "--out", out, "--duration", "1", "--force-cutoff", "5", "--force-highpass", "5"},
       "proprio: error: simulate: the force's high-pass frequency (--force-highpass) 5 Hz must be below its band limit (--force-cutoff) 5 Hz"},
      {{"simulate", tiny, "--out", out, "--duration", "1", "--pressure-cutoff", "500"},
       "proprio: error: simulate: the pressure band limit (--pressure-cutoff) 500 Hz must be below half the sample rate"},
      {{"simulate", tiny, "--out", out, "--duration", "0.01", "--force-rms", "1e300"},
       "proprio: error: simulate: the motion is not finite: the inputs are beyond what double precision holds"},
      {{"simulate", tiny, "--out", out, "--marker-sites", "auto:2", "--markers", (dir / "m.csv").string()},
       "proprio: error: --marker-sites auto:2: auto:N needs a whole number N >= 3"},
      {{"place", tiny, "--count", "1", "--candidates", candidates}, "proprio: error: IMU 'candidate 2' at (0, 0, 5000) is 4999.96 m from the body's nearest unclamped surface node; a site must lie within 0.00504341 m of one (the mesh's longest surface edge; docs/robot-file.md, \"Limits\")"},
      {{"place", tiny, "--count", "1", "--candidates", (dir / "none.txt").string()}, "proprio: error: --candidates: cannot read"},
      {{"export", tiny, "--case", "nowhere", "--out", out}, "proprio: error: no contact case named 'nowhere'; available: 'tip'"},
      {{"modes", tiny, "--count", "100000"}, "proprio: error: modes: count must be in [1, "},
  };
  expect_refused(cases, 1);
  // A force that bends the 40 mm bar by more than 8 mm: the right linear answer, and a warning.
  const Result big = run_proprio({"static", tiny, "--force", "tip=1,0,0", "--probe", "0.005,0.005,0.04"});
  EXPECT_EQ(big.exit_code, 0) << big.out;
  EXPECT_NE(big.out.find("proprio: warning: the displacement at the probe "), std::string::npos) << big.out;
  EXPECT_NE(big.out.find(" of the body's size (0.04 m): beyond 20 % the linear model is outside its range"), std::string::npos) << big.out;
  const Result small = run_proprio({"static", tiny, "--force", "tip=0.001,0,0", "--probe", "0.005,0.005,0.04"});
  EXPECT_EQ(small.exit_code, 0) << small.out;
  EXPECT_EQ(small.out.find("warning"), std::string::npos) << small.out;
}

// Output folders: nothing is written through a symbolic link inside --out, and a rerun leaves
// no snapshot of the previous run behind.
TEST(CliHostile, OutputFolders) {
  const ScratchFolder dir("proprio_cli_hostile_output");
  const std::string tiny = write_file(dir / "tiny.yaml", kTiny).string();
  const fs::path elsewhere = dir / "elsewhere";
  fs::create_directories(elsewhere);
  const fs::path exported = dir / "exported";
  fs::create_directories(exported);
  fs::create_symlink(elsewhere / "K.mtx", exported / "K.mtx");
  const Result e = run_proprio({"export", tiny, "--case", "tip", "--out", exported.string()});
  EXPECT_EQ(e.exit_code, 1) << e.out;
  EXPECT_EQ(e.out, "proprio: error: export: '" + (exported / "K.mtx").string() +
                       "' is a symbolic link: nothing is written through one, it could lead out of '" + exported.string() +
                       "'; remove it\n");
  EXPECT_FALSE(fs::exists(elsewhere / "K.mtx"));

  const fs::path sim = dir / "sim";
  const Result first = run_proprio({"simulate", tiny, "--out", sim.string(), "--duration", "0.02", "--snapshots", "20"});
  ASSERT_EQ(first.exit_code, 0) << first.out;
  const auto count_vtu = [&] {
    int n = 0;
    for (const auto& f : fs::directory_iterator(sim / "snapshots")) n += f.path().extension() == ".vtu";
    return n;
  };
  EXPECT_EQ(count_vtu(), 21);
  const Result second = run_proprio({"simulate", tiny, "--out", sim.string(), "--duration", "0.01", "--snapshots", "2"});
  ASSERT_EQ(second.exit_code, 0) << second.out;
  EXPECT_EQ(count_vtu(), 3);
  const Result none = run_proprio({"simulate", tiny, "--out", sim.string(), "--duration", "0.01", "--snapshots", "0"});
  ASSERT_EQ(none.exit_code, 0) << none.out;
  EXPECT_EQ(count_vtu(), 0);
  EXPECT_FALSE(fs::exists(sim / "snapshots.bin"));
}

// `mesh --vtu` writes the mesh it reports; a robot file of a .msh mesh goes through the same
// checks as gmsh's own meshes, each refusal naming the file.
TEST(CliHostile, MeshVtuAndMshFiles) {
  const ScratchFolder dir("proprio_cli_hostile_mesh");
  const std::string tiny = write_file(dir / "tiny.yaml", kTiny).string();
  const fs::path vtu = dir / "tiny.vtu";
  const Result m = run_proprio({"mesh", tiny, "--vtu", vtu.string()});
  ASSERT_EQ(m.exit_code, 0) << m.out;
  EXPECT_EQ(m.out.rfind("tiny: 170 nodes, 420 tet4 elements, 450 free dof (20 clamped nodes), 1 contact cases, 0 chambers\n", 0), 0u)
      << m.out;
  const std::string xml = proprio::test::read_text(vtu);
  EXPECT_NE(xml.find("<Piece NumberOfPoints=\"170\" NumberOfCells=\"420\">"), std::string::npos) << xml.substr(0, 400);

  const auto msh_robot = [&](const std::string& msh, const std::string& contacts) {
    const std::string path = std::string(PROPRIO_TEST_DATA_DIR) + "/" + msh;
    return write_file(dir / (msh + ".yaml"), "name: column\ngeometry: {kind: msh, path: " + path + "}\nmesh: {element: tet4}\n"
                                                 "material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000}\n"
                                                 "fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]\n" + contacts)
        .string();
  };
  const std::string top = "contacts: [{name: top, region: {group: top}}]\n";
  // the file's physical surface "top" is a contact case; an inverted element is turned, not refused
  const Result column = run_proprio({"mesh", msh_robot("column_tet4.msh", top)});
  ASSERT_EQ(column.exit_code, 0) << column.out;
  EXPECT_EQ(column.out.rfind("column: 344 nodes, 1106 tet4 elements, 900 free dof (44 clamped nodes), 1 contact cases, 0 chambers\n", 0), 0u) << column.out;
  const Result turned = run_proprio({"mesh", msh_robot("two_tets_one_inverted.msh", "")});
  ASSERT_EQ(turned.exit_code, 0) << turned.out;
  EXPECT_EQ(turned.out.rfind("column: 5 nodes, 2 tet4 elements, 6 free dof (3 clamped nodes), 0 contact cases, 0 chambers\n"
                             "  volume 0.333333 m^3",
                             0),
            0u)
      << turned.out;
  const std::string data = PROPRIO_TEST_DATA_DIR;
  const std::vector<Case> cases = {
      {{"mesh", msh_robot("truncated.msh", top)}, "proprio: error: cannot read mesh file '" + data + "/truncated.msh': Could not read nodes"},
      {{"mesh", msh_robot("surface_only.msh", top)},
       "proprio: error: mesh file '" + data + "/surface_only.msh' holds no tetrahedra (no 3D elements to build a model on)"},
      {{"mesh", msh_robot("no_such.msh", top)}, "proprio: error: mesh file '" + data + "/no_such.msh' does not exist"},
      {{"mesh", msh_robot("two_tets_one_inverted.msh", top)}, "proprio: error: contact 'top': the mesh has no surface group 'top' (it has: none)"},
      {{"mesh", tiny, "--vtu", (dir / "no_folder" / "tiny.vtu").string()},
       "proprio: error: VTU: cannot open " + (dir / "no_folder" / "tiny.vtu").string() + " for writing"},
      {{"mesh", tiny, "--vtu", dir.string()}, "proprio: error: VTU: cannot open " + dir.string() + " for writing"},
  };
  expect_refused(cases, 1);
}

// gmsh's watchdog: a limit far below what a real mesh takes (a 50 mm cube at 1.5 mm, some 3 10^5
// tetrahedra, seconds) ends the process with the limit and the option that sets it.
TEST(CliHostile, MeshTimeLimitStopsGmshNamingTheLimitAndTheOption) {
  const ScratchFolder dir("proprio_cli_hostile_watchdog");
  std::string text = kTiny;
  text.replace(text.find("size: [0.01, 0.01, 0.04]"), 24, "size: [0.05, 0.05, 0.05]");
  text.replace(text.find("size: 0.005"), 11, "size: 0.0015");
  const std::string cube = write_file(dir / "cube.yaml", text).string();
  EXPECT_EXIT(run_proprio({"mesh", cube, "--mesh-time-limit", "0.2"}), ::testing::ExitedWithCode(1),
              "^proprio: error: mesh of 'tiny': gmsh ran past the meshing time limit of 0\\.2 s \\(--mesh-time-limit; "
              "docs/robot-file\\.md, \"Limits\"\\); stopped\n$");
}

// simulate's estimate of its time and memory before any work: refused above the caps with the
// estimate and the option that raises the cap.
TEST(CliHostile, SimulateRefusesRunsEstimatedAboveItsCaps) {
  const ScratchFolder dir("proprio_cli_hostile_caps");
  const std::string tiny = write_file(dir / "tiny.yaml", kTiny).string();
  const std::string out = (dir / "out").string();
  const std::string limits = " (docs/simulate-output.md, \"Limits\"): make the duration (--duration) shorter or raise ";
  const std::vector<Case> cases = {
      // 10^7 steps of this robot, which took some 15 minutes before the estimate
      {{"simulate", tiny, "--out", out, "--duration", "1e4"},
       "proprio: error: simulate: a duration of 1e+04 s at dt = 0.001 s is 1e+07 PMI steps on 450 dof, about 632 s and 1.28 GB; "
       "the limits are 600 s (--max-time) and 2 GB (--max-memory)" + limits + "--max-time\n"},
      {{"simulate", tiny, "--out", out, "--duration", "1", "--max-time", "0.001"},
       "proprio: error: simulate: a duration of 1 s at dt = 0.001 s is 1e+03 PMI steps on 450 dof, about 0.0632 s and 0.000308 GB; "
       "the limits are 0.001 s (--max-time) and 2 GB (--max-memory)" + limits + "--max-time\n"},
      {{"simulate", tiny, "--out", out, "--duration", "1", "--max-memory", "1e-6"},
       "proprio: error: simulate: a duration of 1 s at dt = 0.001 s is 1e+03 PMI steps on 450 dof, about 0.0632 s and 0.000308 GB; "
       "the limits are 600 s (--max-time) and 1e-06 GB (--max-memory)" + limits + "--max-memory\n"},
      {{"simulate", tiny, "--out", out, "--duration", "1e4", "--max-memory", "1"},
       "proprio: error: simulate: a duration of 1e+04 s at dt = 0.001 s is 1e+07 PMI steps on 450 dof, about 632 s and 1.28 GB; "
       "the limits are 600 s (--max-time) and 1 GB (--max-memory)" + limits + "--max-time and --max-memory\n"},
  };
  expect_refused(cases, 1);
  EXPECT_FALSE(fs::exists(out));
  // raised caps let a run through
  const Result raised = run_proprio({"simulate", tiny, "--out", out, "--duration", "0.01", "--max-time", "1", "--max-memory", "0.01", "--json"});
  EXPECT_EQ(raised.exit_code, 0) << raised.out;
  EXPECT_NE(raised.out.find("\"step_nonzeros\": 30870.0"), std::string::npos) << raised.out;
}

// identify's inputs, read before any fitting: each bad file is refused with the file, the line
// and column or the column it lacks, each bad option by name.
TEST(CliHostile, IdentifyBadInputs) {
  const ScratchFolder dir("proprio_cli_hostile_identify");
  const std::string tiny = write_file(dir / "tiny.yaml", kTiny).string();
  const std::string markers = write_file(dir / "markers.csv", "t,a.x,a.y,a.z,b.x,b.y,b.z,c.x,c.y,c.z\n0,0,0,0.04,0.01,0,0.04,0,0.01,0.04\n").string();
  const std::string sites = write_file(dir / "sites.txt", "a 0 0 0.04\nb 0.01 0 0.04\nc 0 0.01 0.04\n").string();
  const std::string log = write_file(dir / "log.csv", "t,imu.ax,imu.ay,imu.az,imu.gx,imu.gy,imu.gz\n0,0,0,9.81,0,0,0\n").string();
  const auto file = [&](const std::string& name, const std::string& text) { return write_file(dir / name, text).string(); };
  const std::string out = (dir / "out").string();
  const auto identify = [&](const std::string& m, const std::string& s, const std::string& i, std::vector<std::string> more = {}) {
    std::vector<std::string> args = {"identify", tiny, "--markers", m, "--marker-sites", s, "--inputs", i, "--out", out};
    args.insert(args.end(), more.begin(), more.end());
    return args;
  };
  const std::string no_z = file("no_z.csv", "t,a.x,a.y\n0,0,0\n");
  const std::string nan_t = file("nan_t.csv", "t,a.x,a.y,a.z\n0,0,0,0\nnan,0,0,0\n");
  const std::string inf_cell = file("inf.csv", "t,a.x,a.y,a.z\n0,0,inf,0\n");
  const std::string short_site = file("short_site.txt", "a 0 0\n");
  const std::string mid_imu = file("mid.csv", "t,imu.ax,imu.ay,imu.az,imu.gx,imu.gy,imu.gz,mid.ax\n0,0,0,9.81,0,0,0,0\n");
  const std::string no_gz = file("no_gz.csv", "t,imu.ax,imu.ay,imu.az,imu.gx,imu.gy\n0,0,0,9.81,0,0\n");
  const std::vector<Case> cases = {
      {identify((dir / "none.csv").string(), sites, log), "proprio: error: " + (dir / "none.csv").string() + ": cannot open for reading"},
      {identify(no_z, sites, log), "proprio: error: " + no_z + ": no column `a.z` (marker `a`)"},
      {identify(nan_t, sites, log), "proprio: error: " + nan_t + ": line 3, column 1 (`t`): the time is missing"},
      {identify(inf_cell, sites, log), "proprio: error: " + inf_cell + ": line 2, column 3 (`a.y`): `inf` is not a finite number"},
      {identify(markers, short_site, log), "proprio: error: " + short_site + ": line 1: 3 fields, expected `name x y z` (metres)"},
      {identify(markers, sites, mid_imu), "proprio: error: " + mid_imu + ": line 1, column 8: `mid.ax` is not a column of robot `tiny`'s sensor log"},
      {identify(markers, sites, no_gz), "proprio: error: " + no_gz + ": no column `imu.gz` (IMU `imu` of robot `tiny`)"},
      {identify(markers, sites, log, {"--stage", "all"}), "proprio: error: --stage all: must be static, dynamic or both"},
      {identify(markers, sites, log, {"--fix", "youngs_modulus"}), "proprio: error: --fix: expected NAME=VALUE, got 'youngs_modulus'"},
      {identify(markers, sites, log, {"--fix", "youngs_modulus=nan"}), "proprio: error: --fix youngs_modulus: expected a finite number, got 'nan'"},
      {identify(markers, sites, log, {"--fix", "stiffness=1"}),
       "proprio: error: unknown parameter 'stiffness' (the parameters: youngs_modulus, poisson_ratio, density, rayleigh_mass, rayleigh_stiffness)"},
      {identify(markers, sites, log, {"--force-log", log}), "proprio: error: --force-log needs --case NAME: the contact case it presses"},
      {identify(markers, sites, log, {"--case", "tip"}), "proprio: error: --case tip needs --force-log FILE"},
  };
  expect_refused(cases, 1);
  EXPECT_FALSE(fs::exists(out));
}

// estimate's options and sensor log: refused by option, or with the file, line and column.
TEST(CliHostile, EstimateBadInputs) {
  const ScratchFolder dir("proprio_cli_hostile_estimate");
  // a second IMU: one alone cannot observe r = 4
  std::string two_imus = kTiny;
  two_imus.replace(two_imus.find("]}\nreduction"), 2, ", {name: top, at: [0.0, 0.005, 0.04]}]}");
  const std::string tiny = write_file(dir / "tiny.yaml", two_imus).string();
  const auto file = [&](const std::string& name, const std::string& text) { return write_file(dir / name, text).string(); };
  const std::string imu = "imu.ax,imu.ay,imu.az,imu.gx,imu.gy,imu.gz", top = "top.ax,top.ay,top.az,top.gx,top.gy,top.gz";
  const std::string rest = "0,0,9.81,0,0,0";
  const std::string header = "t," + imu + "," + top + "\n";
  const std::string log = file("log.csv", header + "0," + rest + "," + rest + "\n0.001," + rest + "," + rest + "\n");
  const std::string out = (dir / "out").string();
  const auto estimate = [&](const std::string& l, std::vector<std::string> more = {}) {
    std::vector<std::string> args = {"estimate", tiny, "--log", l, "--out", out};
    args.insert(args.end(), more.begin(), more.end());
    return args;
  };
  const std::string mid_imu = file("mid.csv", "t," + imu + "," + top + ",mid.gx\n0," + rest + "," + rest + ",0\n");
  const std::string no_ax = file("no_ax.csv", "t," + imu.substr(7) + "," + top + "\n0,0,9.81,0,0,0," + rest + "\n");
  const std::string nan_t = file("nan_t.csv", header + "0," + rest + "," + rest + "\n," + rest + "," + rest + "\n");
  const std::string back = file("back.csv", header + "0.002," + rest + "," + rest + "\n0.001," + rest + "," + rest + "\n");
  const std::string word = file("word.csv", header + "0,0,0,g,0,0,0," + rest + "\n");
  const std::string cells = file("cells.csv", header + "0," + rest + "," + rest.substr(2) + "\n");
  const std::vector<Case> cases = {
      {estimate(log, {"--strategy", "Kalman"}), "proprio: error: --strategy: `Kalman` is not a replay strategy (AugmentedKalman, StaticLeastSquares)"},
      {{"estimate", tiny, "--log", "-", "--markers", "m.trc"}, "proprio: error: --log -: --markers, --marker-sites and --force-log need a log file"},
      {{"estimate", tiny, "--log", log}, "proprio: error: --out DIR is required with a log file"},
      {estimate(log, {"--case", "nowhere"}), "proprio: error: --case: `nowhere` is not a contact case of robot `tiny` (tip)"},
      {estimate(log, {"--moving"}), "proprio: error: --moving: robot `tiny` has one contact case; the moving contact is between two or more (replay it with --case)"},
      {estimate(log, {"--moving", "--case", "tip"}), "proprio: error: --moving runs every contact case; it takes no --case"},
      {estimate(log, {"--markers", "m.trc"}), "proprio: error: --markers needs --marker-sites FILE"},
      {estimate((dir / "none.csv").string()), "proprio: error: " + (dir / "none.csv").string() + ": cannot open for reading"},
      {estimate(mid_imu), "proprio: error: " + mid_imu + ": line 1, column 14: `mid.gx` is not a column of robot `tiny`'s sensor log: `mid` names no IMU (imu, top) and no chamber (none)"},
      {estimate(no_ax), "proprio: error: " + no_ax + ": no column `imu.ax` (IMU `imu` of robot `tiny`)"},
      {estimate(nan_t), "proprio: error: " + nan_t + ": line 3, column 1 (`t`): the time is missing"},
      {estimate(back), "proprio: error: " + back + ": line 3, column 1 (`t`): time 0.001 s is not after 0.002 s on line 2 (times must increase strictly)"},
      {estimate(word), "proprio: error: " + word + ": line 2, column 4 (`imu.az`): `g` is not a number"},
      {estimate(cells), "proprio: error: " + cells + ": line 2: 12 cells, the header has 13"},
  };
  expect_refused(cases, 1);
}

// What the user typed reaches the terminal as text: a newline, a tab or an ANSI escape in a file
// name, an option's value or a robot's name is shown as a C escape (printable.hpp).
TEST(CliHostile, UserTextIsEscapedInMessages) {
  const ScratchFolder dir("proprio_cli_hostile_escape");
  const std::string odd = (dir / "a\x1b[2J\nproprio: ok\tb.yaml").string();
  const std::string shown = (dir / "a\\x1b[2J\\nproprio: ok\\tb.yaml").string();
  std::string named = kTiny;
  named.replace(0, 10, "name: \"tiny\\e[31m\\nx\"");
  const std::string bad_name = write_file(dir / "named.yaml", named).string();
  const std::vector<Case> cases = {
      {{"mesh", odd}, "proprio: error: " + shown + ": cannot open robot file"},
      {{"mesh", bad_name}, "proprio: error: " + bad_name + ": "},
  };
  expect_refused(cases, 1);
  const Result named_r = run_proprio({"mesh", bad_name});
  EXPECT_NE(named_r.out.find("tiny\\x1b[31m\\nx"), std::string::npos) << named_r.out;
  EXPECT_EQ(named_r.out.find('\x1b'), std::string::npos) << named_r.out;
  const std::vector<Case> options = {
      {{"simulate", "r.yaml", "--out", "o", "--duration", "\x1b]0;title\x07"}, "--duration: expected a finite number > 0, got '\\x1b]0;title\\x07'"},
      {{"modes", "r.yaml", "--count", "1\n2"}, "--count: expected a whole number >= 1, got '1\\n2'"},
  };
  expect_refused(options, 105);
  for (const std::vector<std::string>& args : {std::vector<std::string>{"mesh", odd}, std::vector<std::string>{"modes", "r.yaml", "--count", "1\n2"}}) {
    const Result r = run_proprio(args);
    EXPECT_EQ(r.out.find('\x1b'), std::string::npos) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), args[0] == "mesh" ? 1 : 2) << r.out;
  }
}
