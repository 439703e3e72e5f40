#pragma once
// Figures for reports (the demo's, identify's residuals): a stack of panels of x-y curves, written
// as DIR/<stem>.dat and DIR/<stem>.gp and drawn by gnuplot (pngcairo) into DIR/<stem>.png.
#include <filesystem>
#include <string>
#include <vector>

namespace proprio::codegen {

struct Curve {
  std::string title;
  std::vector<double> x, y;
  std::string style = "lines";  ///< gnuplot "with" clause
};
struct Panel {
  std::string ylabel;
  std::vector<Curve> curves;
};

/// Writes the data and the script and runs gnuplot; returns the PNG's path. Throws Error naming
/// gnuplot if it is missing (Debian package gnuplot-nox, which ./bootstrap installs) or fails.
std::filesystem::path plot(const std::filesystem::path& dir, const std::string& stem, const std::string& title,
                           const std::string& xlabel, const std::vector<Panel>& panels);

}  // namespace proprio::codegen
