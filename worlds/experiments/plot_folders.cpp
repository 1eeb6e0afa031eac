#include "worlds/experiments/plot_folders.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/log.h"
#include "render/plot_compare.h"
#include "worlds/experiments/internal/sweep_figure.h"
#include "worlds/experiments/sweep_grid.h"
#include "worlds/experiments/sweep_rows.h"

namespace raven::worlds {

namespace fs = std::filesystem;

namespace {

std::vector<std::vector<std::string>> ReadCsvRows(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": cannot be read");
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) rows.push_back(SplitCsvLine(line));
  if (rows.empty()) throw std::runtime_error(p.string() + ": empty");
  return rows;
}

std::vector<render::PlotEvent> Events(const nlohmann::json& j) {
  std::vector<render::PlotEvent> ev;
  if (!j.contains("events") || !j["events"].is_array()) return ev;
  for (const auto& e : j["events"])
    if (e.is_object() && e.contains("t_s") && e["t_s"].is_number())
      ev.push_back({e["t_s"].get<double>(), e.value("vehicle", std::string()), e.value("kind", std::string()),
                    e.value("detail", std::string())});
  return ev;
}

void AddShapes(const WorldSpec& spec, render::CompareFigureOptions* o) {
  o->room_m = spec.room.size_m.head<2>();
  for (const ObstacleSpec& ob : spec.obstacles) {
    render::PlotCircle c;
    c.centre_m = ob.position_m.head<2>();
    c.radius_m = ob.type == "box" ? 0.5 * ob.size_m.head<2>().norm() : ob.radius_m;
    c.label = ob.name;
    o->obstacles.push_back(c);
  }
}

}  // namespace

bool IsCompareFolder(const std::string& dir) { return fs::is_regular_file(fs::path(dir) / "compare.csv"); }
bool IsSweepFolder(const std::string& dir) {
  return fs::is_regular_file(fs::path(dir) / "sweep.json") && fs::is_regular_file(fs::path(dir) / "runs.csv");
}

std::optional<WorldSpec> RecordedScenario(const std::string& run_dir, std::string* why) {
  std::string not_read;
  const std::optional<nlohmann::json> j =
      engine::ReadJsonObject((fs::path(run_dir) / "summary.json").string(), &not_read);
  if (!j) {
    if (why) *why = not_read;
    return std::nullopt;
  }
  std::vector<std::string> sets;
  if (j->contains("overrides") && (*j)["overrides"].is_array())
    for (const auto& s : (*j)["overrides"])
      if (s.is_string()) sets.push_back(s.get<std::string>());
  const std::string source = j->value("source", std::string());
  const std::string text = j->value("scenario_text", std::string());
  const std::string hash = j->value("scenario_hash", std::string());
  // The file, when it is still the one flown; else the text the summary keeps.
  try {
    if (!source.empty() && fs::is_regular_file(source) &&
        (hash.empty() || ContentHash(ReadScenarioFile(source)) == hash))
      return LoadScenario(source, sets);
  } catch (const std::exception&) {
  }
  try {
    if (!text.empty()) return ParseScenario(text, source.empty() ? run_dir + "/summary.json" : source, sets);
  } catch (const std::exception& e) {
    if (why) *why = std::string("the scenario recorded in ") + run_dir + "/summary.json does not parse: " + e.what();
    return std::nullopt;
  }
  if (why) *why = run_dir + "/summary.json records no scenario";
  return std::nullopt;
}

std::vector<std::string> PlotCompareFolder(const std::string& dir, const std::string& out_dir,
                                           const WorldSpec* shapes) {
  const fs::path root(dir);
  const auto rows = ReadCsvRows(root / "compare.csv");
  const std::vector<std::string>& head = rows.front();
  auto col = [&](const std::string& n) {
    for (size_t i = 0; i < head.size(); ++i)
      if (head[i] == n) return static_cast<int>(i);
    throw std::runtime_error((root / "compare.csv").string() + ": no '" + n + "' column");
  };
  const int c_run = col("run"), c_vehicle = col("vehicle"), c_figure = col("figure"), c_value = col("value"),
            c_unit = col("unit");
  render::CompareFigureOptions o;
  o.out_dir = out_dir.empty() ? (root / "plots").string() : out_dir;
  std::map<std::string, size_t> run_of, figure_of;
  for (size_t r = 1; r < rows.size(); ++r) {
    const auto& f = rows[r];
    if (f.size() != head.size())
      throw std::runtime_error((root / "compare.csv").string() + ":" + std::to_string(r + 1) +
                               ": wrong number of fields");
    const std::string& label = f[c_run];
    if (!run_of.count(label)) {
      run_of[label] = o.runs.size();
      render::CompareRun cr;
      cr.label = label;
      std::string sub = label;
      std::replace(sub.begin(), sub.end(), '/', '-');
      cr.dir = (root / sub).string();
      if (!fs::is_regular_file(fs::path(cr.dir) / "timeseries.csv"))
        throw std::runtime_error(cr.dir + ": no timeseries.csv (the run " + label + " of " + dir + ")");
      if (const auto j = engine::ReadJsonObject((fs::path(cr.dir) / "summary.json").string(), nullptr)) {
        cr.events = Events(*j);
        if (o.title.empty()) o.title = j->value("scenario", std::string());
      }
      o.runs.push_back(cr);
    }
    render::CompareRun& cr = o.runs[run_of[label]];
    if (cr.tracked.empty() && !f[c_vehicle].empty()) cr.tracked = f[c_vehicle];
    const std::string& name = f[c_figure];
    if (!figure_of.count(name)) {
      figure_of[name] = o.figures.size();
      o.figures.push_back({name, f[c_unit], {}});
    }
    char* end = nullptr;
    const double v = f[c_value].empty() ? NAN : std::strtod(f[c_value].c_str(), &end);
    o.figures[figure_of[name]].value[label] = v;
  }
  if (o.runs.empty()) throw std::runtime_error((root / "compare.csv").string() + ": no runs");
  if (o.title.empty()) o.title = root.filename().string();
  // The bars: a formation world's headline figures; else every figure some run has.
  const bool formation = figure_of.count("d_min") > 0;
  std::vector<render::CompareFigure> bars;
  const std::vector<std::string> headline = {"d_min",
                                             "departure radius",
                                             "vehicle collisions",
                                             "obstacle collisions",
                                             "tracking error (norm.)",
                                             "formation error (norm.)"};
  auto present = [](const render::CompareFigure& f) {
    bool any = false;
    for (const auto& [label, v] : f.value) any = any || std::isfinite(v);
    return any;
  };
  if (formation) {  // safety first, in this order
    for (const std::string& name : headline)
      if (figure_of.count(name) && present(o.figures[figure_of[name]])) bars.push_back(o.figures[figure_of[name]]);
  } else {
    for (const render::CompareFigure& f : o.figures)
      if (present(f)) bars.push_back(f);
  }
  if (bars.size() > 12) bars.resize(12);
  o.figures = bars;
  std::optional<WorldSpec> recorded;
  if (!shapes) recorded = RecordedScenario(o.runs.front().dir, nullptr);
  if (shapes)
    AddShapes(*shapes, &o);
  else if (recorded)
    AddShapes(*recorded, &o);
  return render::PlotCompare(o);
}

std::vector<std::string> PlotSweepFolder(const std::string& dir, const std::string& out_dir) {
  const fs::path root(dir);
  const std::optional<nlohmann::json> def = engine::ReadJsonObject((root / "sweep.json").string(), nullptr);
  if (!def) throw std::runtime_error((root / "sweep.json").string() + ": missing or unreadable");
  const SweepDefinition d = SweepDefinition::FromJson(*def);
  const auto csv = ReadCsvRows(root / "runs.csv");
  if (csv.front() != RunColumns(d))
    throw std::runtime_error((root / "runs.csv").string() + ": its columns are not those of the sweep in sweep.json");
  std::vector<SweepRow> rows;
  for (size_t r = 1; r < csv.size(); ++r) {
    if (csv[r].size() != csv.front().size())
      throw std::runtime_error((root / "runs.csv").string() + ":" + std::to_string(r + 1) + ": wrong number of fields");
    SweepRow row;
    row.index = std::atoll(csv[r][0].c_str());
    row.fields = csv[r];
    rows.push_back(row);
  }
  if (rows.empty()) throw std::runtime_error((root / "runs.csv").string() + ": no missions");
  const fs::path out = out_dir.empty() ? root / "plots" : fs::path(out_dir);
  if (const std::string bad = engine::MakeOutputFolder(out.string()); !bad.empty()) throw std::runtime_error(bad);
  std::string name = fs::path(d.world_path).stem().string();
  if (const auto j = engine::ReadJsonObject((root / "summary.json").string(), nullptr);
      j && j->is_object() && (*j).contains("scenario") && (*j)["scenario"].is_string())
    name = (*j)["scenario"].get<std::string>();
  std::ostringstream title;
  title
      << name << ": " << rows.size() << " missions against the failure phase θ_fail, one curve per inner/outer pair"
      << "\n(bi/ai: baseline/adaptive inner loop, bo/ao: baseline/adaptive outer loop; a curve is the mean over seeds)";
  std::vector<std::string> files;
  if (!d.theta_rad.empty())
    for (const auto& f : internal::PlotSweepCurvesFigure(d, rows, title.str(), (out / "sweep_curves.png").string()))
      files.push_back(f);
  for (const auto& f : internal::PlotRegionsFigure(d, rows, (out / "regions.png").string())) files.push_back(f);
  return files;
}

}  // namespace raven::worlds
