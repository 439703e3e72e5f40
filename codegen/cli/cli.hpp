#pragma once
// The `proprio` program: one sub-command per file, each registering itself on the CLI11 app.
// Offline code throws proprio::codegen::Error; main() turns it into a message and exit code 1.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "proprio/codegen/fem.hpp"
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

enum class Bound { inclusive, exclusive };
/// CLI11 check of a floating-point option: a finite number >= `min` (Bound::inclusive) or > `min`
/// (Bound::exclusive). NaN and infinities are refused, which CLI11's own range checks let through;
/// the message (CLI11 puts the option's name first) says what is allowed.
CLI::Validator finite_number(double min, Bound bound);

// load_model, parse_vec3, split_assignment, to_json, show_progress: cli_common.hpp.

}  // namespace proprio::cli
