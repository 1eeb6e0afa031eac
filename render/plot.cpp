#include "render/plot.h"
#include "engine/format.h"
#include "render/gnuplot.h"
#include "engine/cores.h"
#include "engine/log.h"
#include "render/internal/figure_file.h"
#include "render/scene.h"

#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <charconv>
#include <complex>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace raven::render {

namespace fs = std::filesystem;

int Table::index(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

Table ReadCsv(const std::string& path, bool numbers_only) {
  std::ifstream in(path);
  if (!in) throw BadInput("cannot read " + path);
  Table t;
  std::string line;
  if (!std::getline(in, line)) throw BadInput(path + ": empty file");
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
      t.names.push_back(cell);
    }
  }
  t.columns.assign(t.names.size(), {});
  // A row of a 64-vehicle run is about 30 kB; a line past 1 MiB is no row.
  constexpr size_t kMaxLine = 1 << 20;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string at = path + ":" + std::to_string(lineno) + ": ";
    if (line.size() > kMaxLine) throw BadInput(at + "a line of more than 1 MiB: not a row of this table");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    size_t c = 0;
    while (std::getline(ss, cell, ',')) {
      if (c == t.names.size()) {  // a field more than the header has
        ++c;
        break;
      }
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (numbers_only && (cell.empty() || *end != '\0'))
        throw BadInput(at + t.names[c] + ": '" + (cell.size() > 40 ? cell.substr(0, 40) + "..." : cell) +
                       "' is not a number");
      t.columns[c++].push_back(v);
    }
    if (c != t.names.size())
      throw BadInput(at + "expected " + std::to_string(t.names.size()) + " columns, got " +
                     (c > t.names.size() ? "more" : std::to_string(c)));
  }
  return t;
}

void AmplitudeSpectrum(const std::vector<double>& x, double sample_hz, std::vector<double>& f_hz,
                       std::vector<double>& amp) {
  f_hz.clear();
  amp.clear();
  const size_t n = x.size();
  if (n < 4) return;
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= n;
  // Hann-windowed, zero-padded to a power of two (the time series' row
  // counts are often prime, 3001 say, where an FFT is no faster than the
  // direct sum): the padding samples the same spectrum on a finer grid, and
  // a sinusoid's peak still reads its amplitude, 2|X|/sum(w).
  size_t m = 1;
  while (m < n) m *= 2;
  std::vector<double> w(m, 0.0);
  double wsum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double h = 0.5 - 0.5 * std::cos(2.0 * M_PI * i / (n - 1));
    w[i] = (x[i] - mean) * h;
    wsum += h;
  }
  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  std::vector<std::complex<double>> X;
  fft.fwd(X, w);
  for (size_t k = 1; k < m / 2 + 1 && k < X.size(); ++k) {
    f_hz.push_back(k * sample_hz / m);
    amp.push_back(2.0 * std::abs(X[k]) / wsum);
  }
}

namespace {

const char* kRotorColours[] = {"#e6194b", "#3cb44b", "#4363d8", "#f58231"};

struct Series {
  std::string file;        // data file
  int xcol = 0, ycol = 0;  // 0-based columns
  double yscale = 1.0;
  std::string expr;  // instead of a column: a constant or expression of x
  std::string title;
  std::string colour = "#000000";
  bool dashed = false;
  std::string points;  // "" = lines; else "every ::a::b" for markers
  int pt = 7;
};

struct Panel {
  std::string ylabel, xlabel = "t [s]", title;
  std::vector<Series> series;
  bool logy = false, equal_axes = false;
  std::vector<std::string> setup;  // extra gnuplot commands
};

struct Figure {
  std::string name, title;
  std::vector<Panel> panels;
  int cols = 1;
};

// A moment marked on every panel against time: a vertical line and its label.
struct TimeMark {
  double t_s = 0;
  std::string label;
  std::string colour = "#aa0000";
  int vehicle = -1;  // column prefix index, -1 = none
  std::string kind;
};

std::string Q(const std::string& s) { return GnuplotString(s); }

std::string Num(double v) { return engine::Significant(v, 9); }

std::string Body(const Figure& f, const std::vector<TimeMark>& marks) {
  std::ostringstream s;
  const int rows = (static_cast<int>(f.panels.size()) + f.cols - 1) / f.cols;
  s << "set multiplot layout " << rows << "," << f.cols << " title " << Q(f.title) << " font ',12'\n";
  for (const Panel& p : f.panels) {
    s << "unset object\nunset arrow\nunset label\nunset logscale\nset size noratio\nset autoscale\nset xrange "
         "[*:*]\nset yrange [*:*]\n";
    s << "set grid lw 0.5 lc rgb '#cccccc'\nset key top right box opaque font ',9'\n";
    s << "set xlabel " << Q(p.xlabel) << "\nset ylabel " << Q(p.ylabel) << "\n";
    s << "set title " << Q(p.title) << "\n";
    if (p.logy)
      s << "set logscale y\nset format y '%.0e'\n";
    else
      s << "set format y '%g'\n";
    if (p.equal_axes) s << "set size ratio -1\n";
    for (const auto& l : p.setup) s << l << "\n";
    if (p.xlabel == "t [s]")
      for (size_t k = 0; k < marks.size(); ++k) {
        const TimeMark& m = marks[k];
        // Labels stepped down the panel so that close marks stay readable.
        s << "set arrow from " << Num(m.t_s) << ", graph 0 to " << Num(m.t_s) << ", graph 1 nohead dt 3 lw 1.5 lc rgb "
          << Q(m.colour) << "\nset label " << Q(m.label) << " at " << Num(m.t_s) << ", graph "
          << Num(0.95 - 0.065 * (k % 5)) << " offset 0.5,0 tc rgb " << Q(m.colour) << " font ',9' front\n";
      }
    s << "plot ";
    for (size_t i = 0; i < p.series.size(); ++i) {
      const Series& r = p.series[i];
      if (i) s << ", \\\n     ";
      if (!r.expr.empty()) {
        s << r.expr;
      } else {
        // The series' own columns, inlined in the script as a datablock ($s0,
        // see PlotRun), or a file with its header.
        s << (r.file.rfind('$', 0) == 0 ? r.file + " " : Q(r.file) + " skip 1 ")
          << (r.points.empty() ? "" : r.points + " ") << "using " << r.xcol + 1 << ":";
        // A plain column when unscaled: gnuplot evaluates an expression per
        // point, which cost as much as reading it. It draws the same: a nan,
        // inf or empty field breaks the line either way.
        if (r.yscale == 1.0)
          s << r.ycol + 1;
        else
          s << "(column(" << r.ycol + 1 << ")*" << Num(r.yscale) << ")";
      }
      if (r.points.empty())
        s << " with lines lw 1.6 lc rgb " << Q(r.colour) << " dt " << (r.dashed ? 2 : 1);
      else
        s << " with points pt " << r.pt << " ps 1.6 lc rgb " << Q(r.colour);
      s << " title " << (r.title.empty() ? std::string("''") : Q(r.title));
    }
    s << "\n";
  }
  s << "unset multiplot\n";
  return s.str();
}

// Vehicle names: prefixes "NAME." of the columns that have a NAME.x, in order
// of appearance (so "formation.g" is not a vehicle, and vehicle i here is
// vehicle i of the simulation and of its video).
std::vector<std::string> Vehicles(const Table& t) {
  std::vector<std::string> v;
  for (const auto& n : t.names) {
    const size_t dot = n.find('.');
    if (dot == std::string::npos) continue;
    const std::string name = n.substr(0, dot);
    if (t.index(name + ".x") < 0) continue;
    bool seen = false;
    for (const auto& x : v) seen = seen || x == name;
    if (!seen) v.push_back(name);
  }
  return v;
}

}  // namespace

// The marks of the time plots: the summary's events when given, else what the
// time series shows (a rotor's lambda first below 1, crashed and down turning
// 1). One mark per vehicle and kind within half a second, at most 12.
std::vector<TimeMark> Marks(const PlotOptions& o, const Table& t, const std::vector<std::string>& veh) {
  static const std::map<std::string, std::string> kColour = {
      {"failure", "#cc0000"},   {"crash", "#000000"},  {"down", "#7f4f24"},
      {"collision", "#e67e00"}, {"health", "#6a3d9a"},  // the health monitor's decisions (scenario key health)
      {"mission", "#1f78b4"}};  // the mission manager's (key mission): retire, land, widen, slow, resume, ...
  std::vector<TimeMark> marks;
  auto add = [&](double t_s, const std::string& v, const std::string& kind, const std::string& detail) {
    const auto c = kColour.find(kind);
    if (c == kColour.end() || !std::isfinite(t_s)) return;  // other events (controller faults, ...) are not drawn
    for (const TimeMark& m : marks)
      if (m.kind == kind && m.label.rfind(v + " ", 0) == 0 && std::abs(m.t_s - t_s) < 0.5) return;
    if (marks.size() >= 12) return;
    int vi = -1;
    for (size_t i = 0; i < veh.size(); ++i)
      if (veh[i] == v) vi = static_cast<int>(i);
    std::string label = (v.empty() ? "" : v + " ") + kind;
    if (kind == "collision" && !detail.empty()) label += " " + detail.substr(0, detail.find(' '));
    if (kind == "health")
      label = (v.empty() ? "" : v + " ") + (detail.rfind("degraded", 0) == 0 ? "degraded" : "healthy");
    if (kind == "mission") label = (v.empty() ? "" : v + " ") + detail.substr(0, detail.find(':'));  // "q1 retire"
    marks.push_back({t_s, label, c->second, vi, kind});
  };
  const int tc = t.index("t");
  if (!o.events.empty()) {
    for (const PlotEvent& e : o.events) add(e.t_s, e.vehicle, e.kind, e.detail);
  } else {
    for (const auto& v : veh) {
      auto first = [&](const std::string& q, auto pred) {
        const int c = t.index(v + "." + q);
        if (c >= 0)
          for (size_t k = 0; k < t.rows(); ++k)
            if (pred(t.columns[c][k])) return t.columns[tc][k];
        return static_cast<double>(NAN);
      };
      double fail = NAN;
      for (int r = 1; r <= 4; ++r)
        fail = std::fmin(fail, first("lambda" + std::to_string(r), [](double x) { return x < 1.0; }));
      add(fail, v, "failure", "");
      add(first("crashed", [](double x) { return x > 0.5; }), v, "crash", "");
      add(first("down", [](double x) { return x > 0.5; }), v, "down", "");
    }
  }
  std::sort(marks.begin(), marks.end(), [](const TimeMark& a, const TimeMark& b) { return a.t_s < b.t_s; });
  return marks;
}

namespace {

// What the figures of one run read: the options, the time series, its time
// column and file, the vehicles and the marked moments.
struct Run {
  const PlotOptions& o;
  const Table& t;
  int tc;                        // the time column
  std::string data;              // timeseries.csv, absolute
  std::vector<std::string> veh;  // vehicle names, in the simulation's order
  std::vector<TimeMark> marks;
  int col(const std::string& v, const std::string& q) const { return t.index(v + "." + q); }
};

// The figures drawn, in order, and "figure: why" for each left out.
struct Figures {
  std::vector<Figure> figs;
  std::vector<std::string>& skipped;
  void add(const Figure& f, const std::string& why_not) {
    if (f.panels.empty())
      skipped.push_back(why_not);
    else
      figs.push_back(f);
  }
};

// The amplitude spectra of the thrusts, written beside the figures.
struct Spectrum {
  std::string file;
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;
};

// Position or attitude against time, commands dashed (figs. 3-1, 3-2): one
// panel per quantity q (label), each scaled by `scale`.
void StateFigure(const Run& r, Figures& out, const std::string& name, const std::string& title,
                 const std::vector<std::pair<std::string, std::string>>& qs, double scale) {
  Figure f{name, title, {}, 1};
  for (const auto& [q, label] : qs) {
    Panel p;
    p.ylabel = label;
    for (size_t i = 0; i < r.veh.size(); ++i) {
      const int c = r.col(r.veh[i], q);
      if (c < 0) continue;
      p.series.push_back(
          {r.data, r.tc, c, scale, "", r.veh[i] + "." + q, VehiclePaletteHex(static_cast<int>(i)), false, "", 7});
      const int cc = r.col(r.veh[i], q + "_cmd");
      if (cc >= 0)
        p.series.push_back({r.data, r.tc, cc, scale, "", r.veh[i] + "." + q + "_cmd",
                            VehiclePaletteHex(static_cast<int>(i)), true, "", 7});
    }
    if (!p.series.empty()) f.panels.push_back(p);
  }
  out.add(f, name + ": no columns");
}

// The trajectory panel's obstacles and room, and x and y ranges that hold
// the paths, the commands and the obstacles, with a margin.
void TrajectorySetup(const Run& r, Panel& p) {
  const PlotOptions& o = r.o;
  int obj = 1;
  for (const PlotCircle& c : o.obstacles)
    p.setup.push_back("set object " + std::to_string(obj++) + " circle at " + Num(c.centre_m.x()) + "," +
                      Num(c.centre_m.y()) + " size " + Num(c.radius_m) +
                      " fc rgb '#dcbd80' fs solid 0.8 border lc rgb '#8a6d3b' front");
  if (o.room_m.x() > 0)
    p.setup.push_back("set object " + std::to_string(obj++) + " rect from " + Num(-o.room_m.x() / 2) + "," +
                      Num(-o.room_m.y() / 2) + " to " + Num(o.room_m.x() / 2) + "," + Num(o.room_m.y() / 2) +
                      " fs empty border lc rgb '#888888' back");
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  auto grow = [&](double x, double y, double rad) {
    x0 = std::min(x0, x - rad), x1 = std::max(x1, x + rad), y0 = std::min(y0, y - rad), y1 = std::max(y1, y + rad);
  };
  for (const PlotCircle& c : o.obstacles) grow(c.centre_m.x(), c.centre_m.y(), c.radius_m);
  for (const auto& v : r.veh)
    for (const std::string sfx : {"", "_cmd"}) {
      const int cx = r.col(v, "x" + sfx), cy = r.col(v, "y" + sfx);
      if (cx < 0 || cy < 0) continue;
      for (size_t row = 0; row < r.t.rows(); ++row) grow(r.t.columns[cx][row], r.t.columns[cy][row], 0.0);
    }
  if (x1 >= x0) {
    const double m = 0.1 * std::max({x1 - x0, y1 - y0, 0.5});
    p.setup.push_back("set xrange [" + Num(x0 - m) + ":" + Num(x1 + m) + "]");
    p.setup.push_back("set yrange [" + Num(y0 - m) + ":" + Num(y1 + m) + "]");
  }
}

// Birds-eye trajectory with start and end marked (figs. 3-5, 6-9), and
// where each marked event happened.
void TrajectoryFigure(const Run& r, Figures& out) {
  Figure f{"trajectory", "Trajectory seen from above", {}, 1};
  Panel p;
  p.xlabel = "x [m]";
  p.ylabel = "y [m]";
  p.equal_axes = true;
  TrajectorySetup(r, p);
  const std::string last = std::to_string(r.t.rows() - 1);
  for (size_t i = 0; i < r.veh.size(); ++i) {
    const int cx = r.col(r.veh[i], "x"), cy = r.col(r.veh[i], "y");
    if (cx < 0 || cy < 0) continue;
    p.series.push_back({r.data, cx, cy, 1.0, "", r.veh[i], VehiclePaletteHex(static_cast<int>(i)), false, "", 7});
    const int cxc = r.col(r.veh[i], "x_cmd"), cyc = r.col(r.veh[i], "y_cmd");
    if (cxc >= 0 && cyc >= 0)
      p.series.push_back(
          {r.data, cxc, cyc, 1.0, "", r.veh[i] + " command", VehiclePaletteHex(static_cast<int>(i)), true, "", 7});
    p.series.push_back({r.data, cx, cy, 1.0, "", i == 0 ? "start" : "", "#000000", false, "every ::0::0", 6});
    p.series.push_back(
        {r.data, cx, cy, 1.0, "", i == 0 ? "end" : "", "#000000", false, "every ::" + last + "::" + last, 2});
  }
  // Where each marked event happened (the row at or after its time), in its colour.
  std::map<std::string, bool> titled;
  for (const TimeMark& m : r.marks) {
    if (m.vehicle < 0) continue;
    const int cx = r.col(r.veh[m.vehicle], "x"), cy = r.col(r.veh[m.vehicle], "y");
    if (cx < 0 || cy < 0) continue;
    const std::vector<double>& tt = r.t.columns[r.tc];
    const size_t row =
        std::min<size_t>(std::lower_bound(tt.begin(), tt.end(), m.t_s - 1e-9) - tt.begin(), r.t.rows() - 1);
    const std::string rs = std::to_string(row);
    const int pt = m.kind == "failure" ? 3 : m.kind == "collision" ? 8 : m.kind == "crash" ? 5 : 9;
    p.series.push_back(
        {r.data, cx, cy, 1.0, "", titled[m.kind] ? "" : m.kind, m.colour, false, "every ::" + rs + "::" + rs, pt});
    titled[m.kind] = true;
  }
  if (!p.series.empty()) f.panels.push_back(p);
  out.add(f, "trajectory: no x, y columns");
}

// Rotor thrusts, effective solid and commanded dashed, one panel per vehicle.
void ThrustsFigure(const Run& r, Figures& out) {
  Figure f{"thrusts", "Rotor thrusts: effective (solid) and applied at the motors after the delay (dashed)", {}, 1};
  for (const auto& v : r.veh) {
    Panel p;
    p.ylabel = "thrust [N]";
    p.title = v;
    for (int k = 1; k <= 4; ++k) {
      const std::string tk = "T" + std::to_string(k);
      const int c = r.col(v, tk), cc = r.col(v, tk + "_applied");
      if (c >= 0) p.series.push_back({r.data, r.tc, c, 1.0, "", tk, kRotorColours[k - 1], false, "", 7});
      if (cc >= 0) p.series.push_back({r.data, r.tc, cc, 1.0, "", tk + " applied", kRotorColours[k - 1], true, "", 7});
    }
    if (!p.series.empty()) f.panels.push_back(p);
  }
  out.add(f, "thrusts: no T1..T4 columns");
}

// Spectrum of the control inputs (figs. 3-8, 5-5): the thrusts applied at
// the motors, one panel per vehicle. Writes the spectra to sp.file.
void ThrustSpectrumFigure(const Run& r, Figures& out, Spectrum& sp) {
  const std::vector<double>& tt = r.t.columns[r.tc];
  const double dt = (tt.back() - tt.front()) / (tt.size() - 1);
  Figure f{"thrust_spectrum", "Amplitude spectrum of the rotor thrusts applied at the motors", {}, 1};
  if (dt > 0) {
    std::vector<std::string>& names = sp.names;
    std::vector<std::vector<double>>& cols = sp.cols;
    names = {"f"};
    std::vector<double> fr, amp;
    for (const auto& v : r.veh) {
      Panel p;
      p.xlabel = "frequency [Hz]";
      p.ylabel = "amplitude [N]";
      p.title = v;
      p.logy = true;
      for (int k = 1; k <= 4; ++k) {
        int c = r.col(v, "T" + std::to_string(k) + "_applied");
        if (c < 0) c = r.col(v, "T" + std::to_string(k));
        if (c < 0) continue;
        AmplitudeSpectrum(r.t.columns[c], 1.0 / dt, fr, amp);
        if (fr.empty()) continue;
        if (cols.empty()) cols.push_back(fr);
        for (double& a : amp) a = std::max(a, 1e-12);
        cols.push_back(amp);
        names.push_back(r.t.names[c]);
        p.series.push_back({sp.file, 0, static_cast<int>(cols.size()) - 1, 1.0, "", "T" + std::to_string(k),
                            kRotorColours[k - 1], false, "", 7});
      }
      if (!p.series.empty()) f.panels.push_back(p);
    }
    if (!cols.empty()) {
      std::ostringstream s;
      for (size_t i = 0; i < names.size(); ++i) s << (i ? "," : "") << names[i];
      s << "\n";
      for (size_t row = 0; row < cols[0].size(); ++row) {
        for (size_t i = 0; i < cols.size(); ++i) s << (i ? "," : "") << Num(cols[i][row]);
        s << "\n";
      }
      engine::WriteTextAtomic(sp.file, s.str());
    }
  }
  out.add(f, "thrust_spectrum: no thrust columns");
}

// Minimum separation d_min(t) (fig. 6-10). Raven's d_min is FCL's distance
// between the vehicles' collision boxes, so contact is d_min = 0, drawn
// dashed; the thesis plots centre distance against the vehicle diameter.
void SeparationFigure(const Run& r, Figures& out) {
  Figure f{"separation", "Minimum separation between vehicle hulls (contact at 0)", {}, 1};
  Panel p;
  p.ylabel = "d_min [m]";
  p.setup.push_back("set offsets 0, 0, graph 0.06, graph 0.05");  // the contact line off the frame's edge
  int i = 0;
  for (size_t c = 0; c < r.t.names.size(); ++c) {
    const std::string& n = r.t.names[c];
    const size_t dot = n.find('.');
    const std::string q = dot == std::string::npos ? n : n.substr(dot + 1);
    if (q.rfind("d_min", 0) != 0) continue;
    const char* kPairColours[] = {"#000000", "#555555", "#999999"};
    p.series.push_back(
        {r.data, r.tc, static_cast<int>(c), 1.0, "", n + " (closest pair)", kPairColours[i++ % 3], false, "", 7});
  }
  if (!p.series.empty())
    p.series.push_back({r.data, 0, 0, 1.0, "0", "contact: hulls touch (d_min = 0)", "#d62728", true, "", 7});
  if (!p.series.empty()) f.panels.push_back(p);
  out.add(f, "separation: no d_min columns");
}

// Rotor effectiveness: the truth, and the estimate dashed where logged (fig. 5-3).
void LambdaFigure(const Run& r, Figures& out) {
  const PlotOptions& o = r.o;
  Figure f{"lambda", "Rotor effectiveness: truth (solid) and estimate (dashed)", {}, 1};
  for (const auto& v : r.veh) {
    Panel p;
    p.ylabel = "lambda [-]";
    p.title = v;
    p.setup.push_back("set yrange [*:1.1]");
    p.setup.push_back("set offsets 0, 0, 0, graph 0.05");  // the lowest truth off the frame's edge
    for (int k = 1; k <= 4; ++k) {
      const std::string lk = "lambda" + std::to_string(k), hk = "lambda_hat" + std::to_string(k);
      const int c = r.col(v, lk), ch = r.col(v, hk);
      if (c >= 0) p.series.push_back({r.data, r.tc, c, 1.0, "", lk, kRotorColours[k - 1], false, "", 7});
      if (ch >= 0) p.series.push_back({r.data, r.tc, ch, 1.0, "", hk, kRotorColours[k - 1], true, "", 7});
    }
    // The inner loop's collective health estimate Lambda_hat_11 (CMRAC's
    // Lambda_hat, MRAC's implied one; 1 for loops without one), dashed:
    // fig. 5-3's curve, against the truth of the rotors above.
    const int cc = r.col(v, "lambda_hat");
    if (cc >= 0)
      p.series.push_back({r.data, r.tc, cc, 1.0, "", "collective estimate (lambda_hat)", "#000000", true, "", 7});
    // The health monitor's band (scenario key health), when the run had one:
    // the estimate's crossings of these decide (with the dwell) the marks.
    if (cc >= 0 && std::isfinite(o.health_degraded_below))
      p.series.push_back(
          {r.data, 0, 0, 1.0, Num(o.health_degraded_below), "health: degraded below", "#6a3d9a", true, "", 7});
    if (cc >= 0 && std::isfinite(o.health_healthy_above))
      p.series.push_back(
          {r.data, 0, 0, 1.0, Num(o.health_healthy_above), "health: healthy above", "#b39ddb", true, "", 7});
    if (!p.series.empty()) f.panels.push_back(p);
  }
  out.add(f, "lambda: no lambda columns");
}

// gnuplot reads a data file once per plotted series, and splits every field
// of each row it reads: a figure of 24 series over one block of its 25
// columns split 1.8 million fields, most of raven plot's time. Each series'
// two columns are written once into the script as a datablock of their own
// ($s0, $s1, ...), as the files have them (%.9g of the same doubles), so the
// script stands alone and gnuplot splits two fields per row and series. A
// series drawn in PNG and SVG, or twice (markers on a line), reads the same
// block. A scaled series (degrees) holds y times the scale as gnuplot would
// have multiplied it (the same doubles: the scale as the script wrote it),
// written exactly (shortest round trip), so that gnuplot evaluates no
// expression per point. Points f's series at the blocks; returns them.
std::string InlineData(Figure& f, const Run& r, const Spectrum& sp) {
  std::vector<std::tuple<const std::vector<std::vector<double>>*, int, int, double>> blocks;  // (columns, x, y, scale)
  std::string block;
  char num[32];
  auto append = [&](double v) { engine::AppendSignificant(block, v, 9); };
  for (Panel& p : f.panels)
    for (Series& s : p.series) {
      if (!s.expr.empty()) continue;
      const std::vector<std::vector<double>>* cols = s.file == r.data    ? &r.t.columns
                                                     : s.file == sp.file ? &sp.cols
                                                                         : nullptr;
      if (!cols) continue;
      const auto key = std::make_tuple(cols, s.xcol, s.ycol, s.yscale);
      auto it = std::find(blocks.begin(), blocks.end(), key);
      const size_t k = static_cast<size_t>(it - blocks.begin());
      const std::string name = "$s" + std::to_string(k);
      if (it == blocks.end()) {
        blocks.push_back(key);
        const std::vector<double>& x = (*cols)[static_cast<size_t>(s.xcol)];
        const std::vector<double>& y = (*cols)[static_cast<size_t>(s.ycol)];
        const std::vector<std::string>& names = cols == &r.t.columns ? r.t.names : sp.names;
        block += "# " + name + ": " + names[static_cast<size_t>(s.xcol)] + ", " + names[static_cast<size_t>(s.ycol)] +
                 (s.yscale == 1.0 ? "" : " times " + Num(s.yscale)) + " of " + s.file + "\n" + name + " << EOD\n";
        const double scale = std::strtod(Num(s.yscale).c_str(), nullptr);
        for (size_t row = 0; row < x.size(); ++row) {
          append(x[row]);
          block += ',';
          if (s.yscale == 1.0) {
            append(y[row]);
          } else {
            const std::to_chars_result tc_r = std::to_chars(num, num + sizeof num, y[row] * scale);
            block.append(num, tc_r.ptr);
          }
          block += '\n';
        }
        block += "EOD\n";
      }
      s.file = name;
      s.xcol = 0;
      s.ycol = 1;
      s.yscale = 1.0;
    }
  return block;
}

// Writes figure f's gnuplot script into `out`, drawing PNG (and SVG) into
// temporary files that CommitFigure renames; returns the script's path.
std::string WriteScript(const Figure& f, const Run& r, const Spectrum& sp, const fs::path& out) {
  const PlotOptions& o = r.o;
  const int h = std::max(o.height, static_cast<int>(f.panels.size()) * 260);
  Figure titled = f;
  if (!o.run_label.empty()) titled.title += "  |  " + o.run_label;
  const std::string block = InlineData(titled, r, sp);
  const std::string body = Body(titled, r.marks);
  const fs::path script = out / (f.name + ".gp");
  std::ostringstream s;
  s << "# Generated by raven plot from " << r.data << "\n";
  s << "set datafile separator ','\nset termoption noenhanced\n" << block;
  s << "set terminal pngcairo size " << o.width << "," << (f.panels.size() > 3 ? h : o.height)
    << " noenhanced font 'Sans,11'\nset output " << Q(internal::FigureTemp((out / (f.name + ".png")).string())) << "\n"
    << body;
  if (o.svg)
    s << "set terminal svg size " << o.width << "," << (f.panels.size() > 3 ? h : o.height)
      << " dynamic noenhanced font 'Sans,12'\nset output "
      << Q(internal::FigureTemp((out / (f.name + ".svg")).string())) << "\n"
      << body;
  s << "unset output\n";
  engine::WriteTextAtomic(script.string(), s.str());
  return script.string();
}

}  // namespace

PlotResult PlotRun(const PlotOptions& o) {
  CheckPlainPath(o.run_dir);
  CheckPlainPath(o.out_dir);
  const fs::path run(o.run_dir);
  const fs::path csv = run / "timeseries.csv";
  if (!fs::exists(csv)) throw BadInput(csv.string() + ": no such file (is " + o.run_dir + " a run folder?)");
  const Table t = ReadCsv(csv.string(), true);
  const int tc = t.index("t");
  if (tc < 0) throw BadInput(csv.string() + ": no 't' column");
  if (t.rows() < 2) throw BadInput(csv.string() + ": fewer than two rows");
  // Any other figure may be NaN (not measured yet: d_min before a second
  // body), but time is a finite number that never goes back.
  for (size_t i = 0; i < t.rows(); ++i)
    if (!std::isfinite(t.columns[tc][i]) || (i > 0 && t.columns[tc][i] < t.columns[tc][i - 1]))
      throw BadInput(csv.string() + ": data row " + std::to_string(i + 1) + ": t is " +
                     (std::isfinite(t.columns[tc][i]) ? "less than the row before's" : "not a finite number"));
  const fs::path out = o.out_dir.empty() ? run / "plots" : fs::path(o.out_dir);
  if (const std::string bad = engine::MakeOutputFolder(out.string()); !bad.empty()) throw std::runtime_error(bad);
  const std::vector<std::string> veh = Vehicles(t);
  const Run r{o, t, tc, fs::absolute(csv).string(), veh, Marks(o, t, veh)};
  PlotResult result;

  // The figures, in order.
  Figures figures{{}, result.skipped};
  StateFigure(r, figures, "position", "Position (commands dashed)", {{"x", "x [m]"}, {"y", "y [m]"}, {"z", "z [m]"}},
              1.0);
  // The thesis's loops command position and heading only: roll and pitch
  // follow from the LQR (3.10), so only the yaw panel has a dashed command.
  StateFigure(r, figures, "attitude", "Attitude (heading command dashed; no roll or pitch command exists)",
              {{"roll", "roll [deg]"}, {"pitch", "pitch [deg]"}, {"yaw", "yaw [deg]"}}, 180.0 / M_PI);
  TrajectoryFigure(r, figures);
  ThrustsFigure(r, figures);
  Spectrum spectrum{(out / "thrust_spectrum.csv").string(), {}, {}};
  ThrustSpectrumFigure(r, figures, spectrum);
  SeparationFigure(r, figures);
  LambdaFigure(r, figures);
  const std::vector<Figure>& figs = figures.figs;

  // One gnuplot script per figure, each writing PNG (and SVG). The figures
  // draw at once, one gnuplot per core; each one drawn is kept even when
  // another fails, and the first failure is then the error.
  std::vector<std::string> scripts;
  for (const Figure& f : figs) scripts.push_back(WriteScript(f, r, spectrum, out));
  const std::vector<std::string> errors = RunGnuplotScripts(o.gnuplot, scripts, engine::CoresAvailable());
  std::string failure;
  for (size_t i = 0; i < figs.size(); ++i) {
    if (!errors[i].empty()) {
      if (failure.empty()) failure = errors[i];
      continue;
    }
    internal::CommitFigure((out / (figs[i].name + ".png")).string());
    if (o.svg) internal::CommitFigure((out / (figs[i].name + ".svg")).string());
    result.files.push_back((out / (figs[i].name + ".png")).string());
    if (o.svg) result.files.push_back((out / (figs[i].name + ".svg")).string());
  }
  if (!failure.empty()) throw std::runtime_error(failure);
  return result;
}

}  // namespace raven::render
