#pragma once
// The `proprio` program: one sub-command per file, each registering itself on the CLI11 app.
// Offline code throws proprio::codegen::Error; main() turns it into a message and exit code 1.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <iosfwd>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/robot.hpp"

namespace proprio::cli {

void add_mesh_command(CLI::App& app);
void add_static_command(CLI::App& app);
void add_modes_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_export_command(CLI::App& app);
void add_reduce_command(CLI::App& app);
void add_place_command(CLI::App& app);
void add_generate_command(CLI::App& app);
void add_identify_command(CLI::App& app);
void add_estimate_command(CLI::App& app);

// The one set of rules for numeric options (README.md, "The `proprio` program"): every floating-point option
// is checked by finite_number() and every integer option by whole_number(); CLI11's own
// PositiveNumber / Range are not used (they let NaN through, print ranges of 309 digits, and
// CLI11 reads "-1" for an unsigned option as 2^64 - 1).
enum class Bound { inclusive, exclusive };
/// CLI11 check of a floating-point option: a finite number >= `min` (Bound::inclusive) or > `min`
/// (Bound::exclusive), and <= `max`. NaN and infinities are refused; the message (CLI11 puts the
/// option's name first) says what is allowed.
CLI::Validator finite_number(double min, Bound bound, double max = std::numeric_limits<double>::infinity());
/// CLI11 check of an integer option: a whole number in [min, max] in decimal digits (no fraction,
/// no exponent); a value beyond 64 bits is refused, not wrapped.
CLI::Validator whole_number(long long min, long long max = std::numeric_limits<long long>::max());

/// The options of every sub-command that meshes a robot file (mesh_command.cpp):
/// --mesh-time-limit SECONDS, gmsh's time limit (codegen::MeshOptions).
std::shared_ptr<codegen::MeshOptions> add_mesh_options(CLI::App& cmd);

// load_model, read_number, parse_vec3, split_assignment, to_json, show_progress: cli_common.hpp.

}  // namespace proprio::cli
