// Figures through gnuplot (plot.hpp).
#include "proprio/codegen/plot.hpp"

#include <cstdlib>
#include <fstream>
#include <iomanip>

#include "proprio/codegen/error.hpp"

namespace proprio::codegen {

std::filesystem::path plot(const std::filesystem::path& dir, const std::string& stem, const std::string& title,
                           const std::string& xlabel, const std::vector<Panel>& panels) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path dat = dir / (stem + ".dat"), gp = dir / (stem + ".gp"), png = dir / (stem + ".png");
  {
    std::ofstream out(dat);
    out << std::setprecision(9);
    int block = 0;
    for (const Panel& p : panels)
      for (const Curve& c : p.curves) {
        if (block++ > 0) out << "\n\n";  // gnuplot data blocks, selected by `index`
        out << "# " << c.title << "\n";
        for (std::size_t i = 0; i < c.x.size(); ++i) out << c.x[i] << ' ' << c.y[i] << '\n';
      }
    if (!out) throw Error("cannot write " + dat.string());
  }
  {
    // gnuplot's single-quoted strings: a quote inside is written twice
    auto quoted = [](const std::string& text) {
      std::string q = "'";
      for (char ch : text) q += ch == '\'' ? std::string("''") : std::string(1, ch);
      return q + "'";
    };
    std::ofstream out(gp);
    const int rows = static_cast<int>(panels.size());
    out << "set terminal pngcairo size 1000," << 260 * rows + 80 << " font 'sans,10'\n"
        << "set output '" << png.filename().string() << "'\n"
        << "set multiplot layout " << rows << ",1 title " << quoted(title) << "\n"
        << "set grid\nset key outside right\n";
    int block = 0;
    for (std::size_t r = 0; r < panels.size(); ++r) {
      out << "set ylabel " << quoted(panels[r].ylabel) << "\n";
      out << (r + 1 == panels.size() ? "set xlabel " + quoted(xlabel) + "\n" : "unset xlabel\n");
      out << "plot ";
      for (std::size_t c = 0; c < panels[r].curves.size(); ++c, ++block)
        out << (c ? ", " : "") << "'" << dat.filename().string() << "' index " << block << " using 1:2 with "
            << panels[r].curves[c].style << " title " << quoted(panels[r].curves[c].title);
      out << "\n";
    }
    out << "unset multiplot\n";
    if (!out) throw Error("cannot write " + gp.string());
  }
  const std::string cmd = "cd '" + dir.string() + "' && gnuplot '" + gp.filename().string() + "' 2>&1";
  if (std::system(("command -v gnuplot >/dev/null 2>&1")) != 0)
    throw Error("gnuplot is not installed (Debian package gnuplot-nox; ./bootstrap installs it): the figures need it");
  if (std::system(cmd.c_str()) != 0 || !std::filesystem::exists(png) || std::filesystem::file_size(png) == 0)
    throw Error("gnuplot failed on " + gp.string());
  return png;
}

}  // namespace proprio::codegen
