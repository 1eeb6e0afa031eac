#include "render/plot_f16.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "engine/log.h"
#include "render/internal/figure_file.h"
#include "render/plot.h"
#include "render/gnuplot.h"

namespace raven::render {
namespace fs = std::filesystem;

namespace {

std::string Q(const std::string& s) { return GnuplotString(s); }

void RunScript(const std::string& gnuplot, const fs::path& script) { RunGnuplotScript(gnuplot, script.string()); }

// One script per terminal: PNG, then SVG.
std::vector<std::string> Draw(const std::string& gnuplot, const fs::path& out, const std::string& name, bool svg,
                              const std::string& body, int w, int h) {
  std::vector<std::string> files;
  for (const bool as_svg : {false, true}) {
    if (as_svg && !svg) continue;
    const fs::path file = out / (name + (as_svg ? ".svg" : ".png"));
    CheckPlainPath(file.string());
    const fs::path script = out / (name + (as_svg ? ".svg.gp" : ".gp"));
    std::ostringstream s;
    s << (as_svg ? "set terminal svg size " : "set terminal pngcairo size ") << w << "," << h
      << " font 'sans,10'\nset output " << Q(internal::FigureTemp(file.string())) << "\nset datafile separator ','\n"
      << "set key top right\nset grid\n"
      << body;
    engine::WriteTextAtomic(script.string(), s.str());
    RunScript(gnuplot, script);
    internal::CommitFigure(file.string());
    files.push_back(file.string());
  }
  return files;
}

}  // namespace

std::vector<std::string> PlotF16(const std::string& dir, const std::string& out_dir, bool svg,
                                 const std::string& gnuplot) {
  const fs::path out = out_dir.empty() ? fs::path(dir) / "plots" : fs::path(out_dir);
  if (const std::string bad = engine::MakeOutputFolder(out.string()); !bad.empty()) throw std::runtime_error(bad);
  std::vector<std::string> files;
  static const std::regex kTable("table_tau([0-9]+)\\.csv");
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string fname = entry.path().filename().string();
    if (!std::regex_match(fname, m, kTable)) continue;
    const std::string tau = m[1];
    const Table table = ReadCsv(entry.path().string());
    // Laws from the table's first column (read as text: ReadCsv keeps numbers).
    std::vector<std::string> laws;
    {
      std::ifstream in(entry.path());
      std::string line;
      std::getline(in, line);
      while (std::getline(in, line)) laws.push_back(line.substr(0, line.find(',')));
    }
    std::vector<std::string> with_series;
    for (const auto& l : laws) {
      std::string file = l;
      if (file == "LQR*") file = "LQRstar";
      if (fs::exists(fs::path(dir) / ("series_" + file + "_tau" + tau + ".csv"))) with_series.push_back(file);
    }
    const std::string delay_ms = std::to_string(std::stoi(tau)) + " ms";
    if (!with_series.empty()) {
      // Figs. 4-6 to 4-8, 4-10: one panel per controller.
      const int rows = static_cast<int>((with_series.size() + 1) / 2);
      for (const bool elevator : {false, true}) {
        std::ostringstream b;
        b << "set multiplot layout " << rows << ",2 title "
          << Q(std::string(elevator ? "Elevator deflection" : "Angle of attack") + ", tau = " + delay_ms) << "\n";
        for (const auto& l : with_series) {
          const std::string csv = (fs::path(dir) / ("series_" + l + "_tau" + tau + ".csv")).string();
          b << "set title " << Q(l) << "\nset xlabel 't [s]'\n";
          if (elevator) {
            b << "set ylabel 'delta_e [deg]'\nplot " << Q(csv)
              << " using 1:6 every ::1 with lines lw 1.5 lc rgb '#1f77b4' title 'delta_e'\n";
          } else {
            b << "set ylabel 'alpha [rad]'\nplot " << Q(csv)
              << " using 1:2 every ::1 with lines dt 2 lw 1.5 lc rgb 'black' title 'command', " << Q(csv)
              << " using 1:4 every ::1 with lines dt 3 lw 1.2 lc rgb '#2ca02c' title 'reference model', " << Q(csv)
              << " using 1:3 every ::1 with lines lw 1.5 lc rgb '#d62728' title 'alpha'\n";
          }
        }
        b << "unset multiplot\n";
        const auto f = Draw(gnuplot, out, std::string(elevator ? "elevator" : "alpha") + "_tau" + tau, svg, b.str(),
                            1400, 260 * rows + 60);
        files.insert(files.end(), f.begin(), f.end());
      }
    }
    // Fig. 4-9: the cost J (4.79)-(4.80) per controller, log scale.
    const int jcol = table.index("J");
    if (jcol >= 0) {
      const fs::path data = out / ("cost_tau" + tau + ".dat");
      std::ostringstream d;
      for (size_t i = 0; i < laws.size() && i < table.rows(); ++i)
        d << i << "," << laws[i] << "," << table.columns[jcol][i] << "\n";
      engine::WriteTextAtomic(data.string(), d.str());
      std::ostringstream b;
      b << "set title " << Q("Cost J normalised by LQR*, tau = " + delay_ms) << "\nset style fill solid 0.7\n"
        << "set boxwidth 0.6\nset logscale y\nset ylabel 'J'\nset yrange [0.5:*]\nunset key\n"
        << "plot " << Q(data.string())
        << " using 1:3:xtic(2) with boxes lc rgb '#1f77b4', '' using 1:3:(sprintf('%.3g',$3)) with labels offset 0,1\n";
      const auto f = Draw(gnuplot, out, "cost_tau" + tau, svg, b.str(), 1000, 600);
      files.insert(files.end(), f.begin(), f.end());
    }
  }
  if (files.empty())
    throw std::runtime_error(dir + ": no table_tauNNN.csv to plot (run raven f16 --delay S --series --out DIR)");
  return files;
}

}  // namespace raven::render
