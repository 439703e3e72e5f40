// Every sub-command of `proprio` on hostile input (issue 24): each case asserts the exact outcome,
// a non-zero exit status with the message naming the option, key or file and what is allowed, or
// a correct answer. The program runs in this process (proprio::cli::run(), what main() calls):
// options are refused while the command line is parsed, before any model is built, and the cases
// that need a model use one tiny robot.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "run.hpp"
#include "support/scratch_files.hpp"

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string out;  // stdout and stderr together
};

Result run_proprio(std::vector<std::string> args) {
  args.insert(args.begin(), "proprio");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  std::ostringstream out;
  std::streambuf* const cout = std::cout.rdbuf(out.rdbuf());
  std::streambuf* const cerr = std::cerr.rdbuf(out.rdbuf());
  Result r;
  r.exit_code = proprio::cli::run(static_cast<int>(argv.size()), argv.data());
  std::cout.rdbuf(cout);
  std::cerr.rdbuf(cerr);
  r.out = out.str();
  return r;
}

fs::path scratch(const std::string& test) { return proprio::test::scratch_folder("proprio_cli_hostile", test); }

fs::path write_file(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
  return file;
}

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
  };
  expect_refused(cases, 105);
}

// Robot files that are not robot files, and numbers the model would not survive, through the
// CLI: the error (exit status 1) names the file and the key.
TEST(CliHostile, RobotFilesEveryCommandRefuses) {
  const fs::path dir = scratch("robot_files");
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
  const fs::path dir = scratch("model");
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
  const fs::path dir = scratch("output");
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
