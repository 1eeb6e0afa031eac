#include "worlds/view/view_folder.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/log.h"
#include "render/scene.h"
#include "worlds/experiments/compare.h"
#include "worlds/experiments/data_paths.h"
#include "worlds/experiments/plot_folders.h"
#include "worlds/mission_render/mission_renderer.h"

namespace raven::worlds {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Debian's libjs-three: where the page's three.js is found when the data
// folder has no copy (a build tree; `cmake --install` copies it).
const char* const kSystemThreeDir = "/usr/share/javascript/three";

// A problem with the folder being viewed: said in the terminal and in the page.
struct Problem : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// One CSV line split into fields ("" quotes a quote, as CsvLine writes).
std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> f(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        f.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        f.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      f.emplace_back();
    } else if (c != '\r') {
      f.back() += c;
    }
  }
  return f;
}

// The rows of a CSV file, the header first. A row with another number of
// fields than the header is a Problem naming the file and line, unless it is
// the last line (a file cut short while it was written): that row is left
// out and *cut (when given) says so. A missing or empty file is a Problem.
std::vector<std::vector<std::string>> ReadCsv(const fs::path& path, std::string* cut = nullptr) {
  std::ifstream in(path);
  if (!in) throw Problem(path.string() + " is missing");
  std::vector<std::vector<std::string>> rows;
  std::string line;
  size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() && in.eof()) break;
    rows.push_back(SplitCsv(line));
    if (rows.size() > 1 && rows.back().size() != rows.front().size()) {
      const std::string where = path.string() + ":" + std::to_string(n) + ": " + std::to_string(rows.back().size()) +
                                " fields where the header has " + std::to_string(rows.front().size());
      if (!cut || in.peek() != std::char_traits<char>::eof()) throw Problem(where + " (the file is damaged)");
      rows.pop_back();
      *cut = where + ": the file is cut short; the " + std::to_string(rows.size() - 1) + " rows before are shown";
    }
  }
  if (rows.empty()) throw Problem(path.string() + " is empty");
  return rows;
}

double Number(const std::string& s) {
  if (s.empty()) return NAN;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' ? v : NAN;
}

// x * scale rounded, or null for a value that is not finite.
json Scaled(double x, double scale) {
  if (!std::isfinite(x)) return nullptr;
  return static_cast<long long>(std::llround(x * scale));
}

// Values as the page reads them: little-endian float32, base64 ({"f32":
// "..."}). The page views the decoded bytes as a Float32Array without
// parsing a number; a value that is not finite stays NaN. float32 keeps 7
// digits: 2 um at 16 m, far below what is drawn.
json Float32Base64(const std::vector<double>& values) {
  static const char* const kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<unsigned char> bytes(values.size() * 4);
  for (size_t i = 0; i < values.size(); ++i) {
    const float f = std::isfinite(values[i]) ? static_cast<float>(values[i]) : std::numeric_limits<float>::quiet_NaN();
    uint32_t u;
    std::memcpy(&u, &f, 4);
    for (int b = 0; b < 4; ++b) bytes[i * 4 + b] = static_cast<unsigned char>(u >> (8 * b));
  }
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t n = (uint32_t(bytes[i]) << 16) | (i + 1 < bytes.size() ? uint32_t(bytes[i + 1]) << 8 : 0) |
                       (i + 2 < bytes.size() ? uint32_t(bytes[i + 2]) : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[n & 63] : '=';
  }
  return {{"f32", out}};
}

// `colours`: each vehicle's "#rrggbb", that of the videos and plots (VehiclePaletteHex of its index in the scenario).
json SceneJson(const render::Scene& s, const std::vector<std::string>& colours) {
  json j;
  j["title"] = s.title;
  j["room"] = {s.room_m.x(), s.room_m.y(), s.room_m.z()};
  j["walls"] = s.walls;
  j["obstacles"] = json::array();
  for (const auto& o : s.obstacles)
    j["obstacles"].push_back({{"type", o.type == render::ObstacleGeom::Type::kBox ? "box" : "pillar"},
                              {"position", {o.position_m.x(), o.position_m.y(), o.position_m.z()}},
                              {"radius", o.radius_m},
                              {"height", o.height_m},
                              {"size", {o.size_m.x(), o.size_m.y(), o.size_m.z()}}});
  j["vehicles"] = json::array();
  for (size_t i = 0; i < s.vehicles.size(); ++i) {
    const auto& v = s.vehicles[i];
    json hubs = json::array();
    for (const auto& h : v.hubs_B) hubs.push_back({h.x(), h.y(), h.z()});
    j["vehicles"].push_back({{"name", v.name},
                             {"arm", v.arm_m},
                             {"rotor_radius", v.rotor_radius_m},
                             {"body_height", v.body_height_m},
                             {"colour", colours[i]},
                             {"hubs", hubs}});
  }
  return j;
}

// The scene when the scenario is not known: the default room, the vehicles
// the time series names with the default geometry.
render::Scene FallbackScene(const std::vector<std::string>& names) {
  render::Scene s;
  for (const auto& n : names) {
    render::VehicleGeom g;
    g.name = n;
    g.hubs_B = render::PlusHubs(g.arm_m);
    s.vehicles.push_back(g);
  }
  return s;
}

// The vehicles of a time-series header: every NAME with NAME.x, NAME.y, NAME.z.
std::vector<std::string> VehicleNames(const std::vector<std::string>& head) {
  std::vector<std::string> names;
  for (const auto& c : head)
    if (c.size() > 2 && c.compare(c.size() - 2, 2, ".x") == 0) {
      const std::string n = c.substr(0, c.size() - 2);
      if (std::find(head.begin(), head.end(), n + ".y") != head.end() &&
          std::find(head.begin(), head.end(), n + ".z") != head.end())
        names.push_back(n);
    }
  return names;
}

// The rows of the time series kept for the page: every `stride`-th, and the last.
std::vector<size_t> KeptRows(const std::vector<std::vector<double>>& rows, double rate_hz, long long max_rows,
                             size_t vehicles, size_t* stride) {
  const size_t n = rows.size();
  size_t s = 1;
  if (n > 2) {
    const double dt = (rows.back()[0] - rows.front()[0]) / static_cast<double>(n - 1);
    if (dt > 0 && rate_hz > 0) s = std::max<size_t>(1, static_cast<size_t>(std::ceil(1.0 / (rate_hz * dt) - 1e-9)));
    const long long budget =
        std::max<long long>(1, max_rows / std::max<long long>(1, static_cast<long long>(vehicles)));
    s = std::max(s, static_cast<size_t>((static_cast<long long>(n) + budget - 1) / budget));
  }
  std::vector<size_t> kept;
  for (size_t i = 0; i < n; i += s) kept.push_back(i);
  if (!kept.empty() && kept.back() != n - 1) kept.push_back(n - 1);
  *stride = s;
  return kept;
}

// The per-vehicle series of the page, float32 in SI units (Float32Base64),
// row after row: positions [m], angles [rad] (yaw unwrapped, so that it
// interpolates), thrusts [N], effectiveness and its estimate [1].
json VehicleSeries(const std::string& name, const std::vector<std::string>& head,
                   const std::vector<std::vector<double>>& rows, const std::vector<size_t>& kept) {
  auto col = [&](const std::string& f) -> int {
    const auto it = std::find(head.begin(), head.end(), name + "." + f);
    return it == head.end() ? -1 : static_cast<int>(it - head.begin());
  };
  auto series = [&](const std::vector<std::string>& fields, bool unwrap_last) {
    std::vector<int> cols;
    for (const auto& f : fields) cols.push_back(col(f));
    if (std::find(cols.begin(), cols.end(), -1) != cols.end()) return json();
    std::vector<double> a;
    a.reserve(kept.size() * cols.size());
    double prev = NAN, offset = 0.0;
    for (size_t r : kept)
      for (size_t k = 0; k < cols.size(); ++k) {
        double x = rows[r][static_cast<size_t>(cols[k])];
        if (unwrap_last && k + 1 == cols.size() && std::isfinite(x)) {
          if (std::isfinite(prev)) offset -= 2 * M_PI * std::round((x + offset - prev) / (2 * M_PI));
          x += offset;
          prev = x;
        }
        a.push_back(x);
      }
    return Float32Base64(a);
  };
  json v;
  v["name"] = name;
  v["pos"] = series({"x", "y", "z"}, false);
  v["att"] = series({"roll", "pitch", "yaw"}, true);
  v["lambda"] = series({"lambda1", "lambda2", "lambda3", "lambda4"}, false);
  v["thrust"] = series({"T1", "T2", "T3", "T4"}, false);
  v["lambda_hat"] = series({"lambda_hat"}, false);
  v["cmd"] = series({"x_cmd", "y_cmd", "z_cmd"}, false);
  // The first row at which it is down or crashed (the time series' flags).
  for (const char* flag : {"down", "crashed"}) {
    const int c = col(flag);
    v[std::string(flag) + "_t"] = nullptr;
    if (c < 0) continue;
    for (const auto& row : rows)
      if (row[static_cast<size_t>(c)] > 0.5) {
        v[std::string(flag) + "_t"] = row[0];
        break;
      }
  }
  return v;
}

json EventsJson(const json& summary) {
  json events = json::array();
  if (summary.contains("events") && summary["events"].is_array())
    for (const auto& e : summary["events"]) {
      if (!e.is_object() || !e.contains("t_s") || !e["t_s"].is_number()) continue;
      json ev = {{"t", e["t_s"].get<double>()},
                 {"vehicle", e.value("vehicle", std::string())},
                 {"kind", e.value("kind", std::string())},
                 {"detail", e.value("detail", std::string())}};
      // A collision's detail is "CLASS (OBJECT)" (Simulation::record_contact):
      // pillar, wall, floor, leading, trailing, opposite, other, other-pillar, ...
      if (ev["kind"] == "collision") {
        const std::string d = ev["detail"];
        const size_t paren = d.find(" (");
        ev["class"] = d.substr(0, paren);
        ev["with"] = paren == std::string::npos || d.back() != ')' ? "" : d.substr(paren + 2, d.size() - paren - 3);
      }
      events.push_back(ev);
    }
  return events;
}

// A few figures of the run for the page's header.
json SummaryFigures(const json& summary) {
  json f = json::object();
  for (const char* k : {"scenario", "status", "inner_loop", "outer_loop", "seed", "simulated_s", "state_hash"})
    if (summary.contains(k)) f[k] = summary[k];
  return f;
}

// One run of the page: its scene, decimated series, events and figures. A
// run that cannot be shown (no time series) is still returned, with
// "problem" set; lesser problems (no summary, no scenario) are appended to
// `problems` and the run is drawn without what is missing.
json RunJson(const fs::path& dir, const std::string& label, const ViewOptions& o, std::vector<std::string>* problems) {
  json run;
  run["label"] = label;
  run["dir"] = dir.string();
  std::string why;
  const std::optional<json> summary = engine::ReadJsonObject((dir / "summary.json").string(), &why);
  if (!summary) problems->push_back(why + ": the run's events and scenario are not known");
  run["events"] = summary ? EventsJson(*summary) : json::array();
  run["figures"] = summary ? SummaryFigures(*summary) : json::object();
  std::vector<std::vector<std::string>> text;
  try {
    std::string cut;
    text = ReadCsv(dir / "timeseries.csv", &cut);
    if (!cut.empty()) problems->push_back(cut);
    if (text.size() < 2) throw Problem((dir / "timeseries.csv").string() + " has a header and no rows");
    if (text.front().empty() || text.front()[0] != "t")
      throw Problem((dir / "timeseries.csv").string() + ":1: the first column is not t: not a Raven time series");
  } catch (const Problem& e) {
    run["problem"] = e.what();
    problems->push_back(std::string(e.what()) + ": run " + label + " cannot be replayed");
    return run;
  }
  const std::vector<std::string> head = text.front();
  std::vector<std::vector<double>> rows;
  for (size_t r = 1; r < text.size(); ++r) {
    std::vector<double> row;
    std::string bad;  // why the row is not one of a time series
    for (size_t c = 0; c < text[r].size(); ++c) {
      const std::string& f = text[r][c];
      char* end = nullptr;
      row.push_back(f.empty() ? NAN : std::strtod(f.c_str(), &end));
      // A figure may be NaN (d_min before it is measured), written "nan"; text is no figure.
      if (bad.empty() && (f.empty() || *end != '\0'))
        bad = (c < head.size() ? head[c] : "a field") + ": '" + (f.size() > 40 ? f.substr(0, 40) + "..." : f) +
              "' is not a number";
    }
    if (bad.empty() && !std::isfinite(row[0])) bad = "t is not a number";
    if (bad.empty() && !rows.empty() && row[0] < rows.back()[0]) bad = "t is less than the row before's";
    if (!bad.empty()) {
      run["problem"] = (dir / "timeseries.csv").string() + ":" + std::to_string(r + 1) + ": " + bad;
      problems->push_back(run["problem"].get<std::string>());
      return run;
    }
    rows.push_back(std::move(row));
  }
  const std::vector<std::string> names = VehicleNames(head);
  std::string scenario_why;
  const std::optional<WorldSpec> spec = summary ? RecordedScenario(dir.string(), &scenario_why) : std::nullopt;
  if (summary && !spec) problems->push_back(scenario_why + ": run " + label + " is drawn in the default room");
  render::Scene scene = spec ? SceneFromSpec(*spec) : FallbackScene(names);
  // The scene's vehicles in the time series' order (the page pairs them by
  // index), each keeping the colour of its index in the scenario.
  std::vector<render::VehicleGeom> ordered;
  std::vector<std::string> colours;
  for (const auto& n : names)
    for (size_t i = 0; i < scene.vehicles.size(); ++i)
      if (scene.vehicles[i].name == n) {
        ordered.push_back(scene.vehicles[i]);
        colours.push_back(render::VehiclePaletteHex(static_cast<int>(i)));
      }
  if (ordered.size() != names.size()) {
    scene = FallbackScene(names);
    ordered = scene.vehicles;
    colours.clear();
    for (size_t i = 0; i < names.size(); ++i) colours.push_back(render::VehiclePaletteHex(static_cast<int>(i)));
  }
  scene.vehicles = ordered;
  run["scene"] = SceneJson(scene, colours);
  if (spec)
    run["propwash"] = {{"enabled", spec->propwash.enabled},
                       {"spreading_rate", spec->propwash.spreading_rate},
                       {"cutoff_widths", spec->propwash.cutoff_widths}};
  size_t stride = 1;
  const std::vector<size_t> kept = KeptRows(rows, o.rate_hz, o.max_rows, names.size(), &stride);
  json t = json::array();
  for (size_t r : kept) t.push_back(std::round(rows[r][0] * 1e6) / 1e6);
  run["t"] = t;
  run["rows"] = rows.size();
  run["stride"] = stride;
  const auto dmin = std::find(head.begin(), head.end(), "d_min");
  if (dmin != head.end()) {
    std::vector<double> d;
    for (size_t r : kept) d.push_back(rows[r][static_cast<size_t>(dmin - head.begin())]);
    run["d_min"] = Float32Base64(d);
  }
  run["vehicles"] = json::array();
  for (const auto& n : names) run["vehicles"].push_back(VehicleSeries(n, head, rows, kept));
  // The first failure, the moment the compare clock is aligned on.
  run["failure_t"] = nullptr;
  for (const auto& e : run["events"])
    if (e["kind"] == "failure" && (run["failure_t"].is_null() || e["t"].get<double>() < run["failure_t"].get<double>()))
      run["failure_t"] = e["t"];
  run["end_t"] = rows.back()[0];
  return run;
}

// The shift of each run's clock on the page's clock, as compare.mp4 lines
// its runs up (PlanCompareVideo, here at 1 ms frames): the earliest failure
// at its own time, a later one moved back onto it.
std::vector<double> FailureShifts(const json& runs) {
  CompareResult r;
  std::vector<size_t> tiles;
  const double fps = 1000.0;
  for (const auto& run : runs) {
    RunSummary s;
    const json failure = run.value("failure_t", json()), end = run.value("end_t", json());
    if (failure.is_number()) s.events.push_back({failure.get<double>(), "", "failure", ""});
    r.runs.push_back(s);
    tiles.push_back(end.is_number() ? static_cast<size_t>(std::floor(end.get<double>() * fps)) + 1 : 0);
  }
  const CompareVideoPlan plan = PlanCompareVideo(r, tiles, fps);
  std::vector<double> shift;
  for (size_t k : plan.shift) shift.push_back(static_cast<double>(k) / fps);
  return shift;
}

// The table of compare.csv as the page shows it: a row per figure (and
// vehicle), a column per run.
json CompareTable(const std::vector<std::vector<std::string>>& rows, std::vector<std::string>* labels) {
  const auto& head = rows.front();
  auto col = [&](const std::string& n) {
    const auto it = std::find(head.begin(), head.end(), n);
    if (it == head.end()) throw Problem("compare.csv: no '" + n + "' column: not a raven compare table");
    return static_cast<size_t>(it - head.begin());
  };
  const size_t c_run = col("run"), c_vehicle = col("vehicle"), c_figure = col("figure"), c_value = col("value"),
               c_unit = col("unit"), c_status = col("status");
  std::vector<std::string> keys;
  std::map<std::string, json> table;
  for (size_t r = 1; r < rows.size(); ++r) {
    const auto& f = rows[r];
    if (std::find(labels->begin(), labels->end(), f[c_run]) == labels->end()) labels->push_back(f[c_run]);
    const std::string key = f[c_figure] + (f[c_vehicle].empty() ? "" : " (" + f[c_vehicle] + ")");
    if (!table.count(key)) {
      keys.push_back(key);
      table[key] = {{"figure", key}, {"unit", f[c_unit]}, {"values", json::object()}};
    }
    table[key]["values"][f[c_run]] = f[c_status] == "ok" ? f[c_value] : f[c_status];
  }
  json out = json::array();
  for (const auto& k : keys) out.push_back(table[k]);
  return out;
}

// A sweep point's outcome, the colour of its mark: error, down (the failed
// vehicle went down), a collision class (the first of runs.csv's c_*
// columns that is not 0), or none.
std::string Outcome(const std::map<std::string, std::string>& p) {
  if (p.at("status") != "ok") return "error";
  if (p.count("failed_vehicle_down") && (p.at("failed_vehicle_down") == "1" || p.at("failed_vehicle_down") == "true"))
    return "down";
  for (const char* c : {"c_pillar", "c_trailing", "c_leading", "c_opposite", "c_other", "c_wall"})
    if (p.count(c) && Number(p.at(c)) > 0) return std::string(c).substr(2);
  return "none";
}

std::string Relative(const fs::path& to, const fs::path& from_dir) {
  return fs::relative(fs::absolute(to), fs::absolute(from_dir)).generic_string();
}

json SweepJson(const fs::path& dir, const fs::path& out_dir, const ViewOptions& o, std::vector<std::string>* problems) {
  json sweep;
  std::string why;
  const std::optional<json> def = engine::ReadJsonObject((dir / "sweep.json").string(), &why);
  if (!def) throw Problem(why);
  sweep["dir"] = fs::absolute(dir).lexically_normal().string();
  sweep["world"] = def->value("world_path", std::string());
  std::string cut;
  const auto rows = ReadCsv(dir / "runs.csv", &cut);
  if (!cut.empty()) problems->push_back(cut);
  const auto& head = rows.front();
  for (const char* need : {"index", "theta_fail_rad", "loss", "combo", "status", "d_min_m", "departure_radius_m"})
    if (std::find(head.begin(), head.end(), need) == head.end())
      throw Problem((dir / "runs.csv").string() + ": no '" + need + "' column: not a raven sweep table");
  std::vector<std::string> set_cols;
  for (const auto& h : head)
    if (h.rfind("set:", 0) == 0) set_cols.push_back(h);
  sweep["sets"] = set_cols;
  sweep["points"] = json::array();
  for (size_t r = 1; r < rows.size(); ++r) {
    std::map<std::string, std::string> p;
    for (size_t c = 0; c < head.size(); ++c) p[head[c]] = rows[r][c];
    json pt = {{"index", std::atoll(p["index"].c_str())},
               {"theta", Number(p["theta_fail_rad"])},
               {"loss", p["loss"]},
               {"combo", p["combo"]},
               {"seed_rep", p.count("seed_rep") ? std::atoll(p["seed_rep"].c_str()) : 0},
               {"status", p["status"]},
               {"outcome", Outcome(p)},
               {"d_min", Scaled(Number(p["d_min_m"]), 1000.0)},
               {"departure", Scaled(Number(p["departure_radius_m"]), 1000.0)},
               {"collisions", p.count("collisions") ? p["collisions"] : ""},
               {"failure_t", p.count("failure_time_s") ? p["failure_time_s"] : ""}};
    json sets = json::object();
    for (const auto& s : set_cols) sets[s.substr(4)] = p[s];
    pt["set"] = sets;
    // A point flown before (raven run --sweep-point) has its replay.
    const fs::path point = dir / "points" / p["index"];
    pt["replay"] = nullptr;
    if (fs::is_regular_file(point / "timeseries.csv")) {
      ViewOptions po = o;
      po.in_dir = point.string();
      po.out_dir = (point / "view").string();
      if (!fs::is_regular_file(point / "view" / "index.html")) {
        const ViewResult pr = WriteViewFolder(po);
        for (const auto& q : pr.problems) problems->push_back(q);
      }
      pt["replay"] = Relative(point / "view" / "index.html", out_dir);
    }
    sweep["points"].push_back(pt);
  }
  return sweep;
}

// Written afresh and renamed over `to` (engine::WriteTextAtomic): a link
// at `to` is replaced, never written through.
void CopyFile(const fs::path& from, const fs::path& to) {
  std::ifstream in(from, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in.good() && !in.eof()) throw std::runtime_error("cannot copy " + from.string() + " to " + to.string());
  if (!in) throw std::runtime_error("cannot read " + from.string());
  engine::WriteTextAtomic(to.string(), text.str());
}

void WriteScript(const fs::path& path, const std::string& name, const json& j) {
  engine::WriteTextAtomic(path.string(), "ravenData(" + json(name).dump() + ", " + j.dump(-1, ' ', true) + ");\n");
}

// A run folder that is a point of a sweep (SWEEP/points/INDEX) links back to the sweep's page.
json BackLink(const fs::path& dir, const fs::path& out_dir) {
  const fs::path abs = fs::absolute(dir).lexically_normal();
  const fs::path sweep = abs.parent_path().parent_path();
  if (abs.parent_path().filename() == "points" && fs::is_regular_file(sweep / "sweep.json") &&
      fs::is_regular_file(sweep / "view" / "index.html"))
    return {{"label", "sweep map"}, {"href", Relative(sweep / "view" / "index.html", out_dir)}};
  return nullptr;
}

}  // namespace

std::string ViewKind(const std::string& dir) {
  if (IsSweepFolder(dir)) return "sweep";
  if (IsCompareFolder(dir)) return "compare";
  if (fs::is_regular_file(fs::path(dir) / "timeseries.csv") || fs::is_regular_file(fs::path(dir) / "summary.json"))
    return "run";
  return "";
}

ViewAssets FindViewAssets() {
  ViewAssets a;
  std::string looked;
  std::string data;
  try {
    data = FindDataDir().path;
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("raven view: no page assets: ") + e.what());
  }
  const fs::path page = fs::path(data) / "worlds" / "view" / "web";
  if (!fs::is_regular_file(page / "index.html"))
    throw std::runtime_error("raven view: no page assets: " + (page / "index.html").string() + " is missing");
  a.page_dir = page.string();
  // The copy `cmake --install` made, else the system package itself.
  for (const fs::path& d : {page, fs::path(kSystemThreeDir)}) {
    looked += (looked.empty() ? "" : ", ") + d.string();
    if (a.three_js.empty() && fs::is_regular_file(d / "three.min.js")) a.three_js = (d / "three.min.js").string();
    for (const fs::path& oc : {d / "OrbitControls.js", d / "examples/js/controls/OrbitControls.js"})
      if (a.orbit_controls_js.empty() && fs::is_regular_file(oc)) a.orbit_controls_js = oc.string();
  }
  if (a.three_js.empty() || a.orbit_controls_js.empty())
    throw std::runtime_error("raven view: three.js not found (three.min.js and OrbitControls.js in " + looked +
                             "): install Debian's libjs-three");
  return a;
}

ViewResult WriteViewFolder(const ViewOptions& o) {
  ViewResult res;
  const fs::path in(o.in_dir);
  const fs::path out = o.out_dir.empty() ? in / "view" : fs::path(o.out_dir);
  const ViewAssets assets = FindViewAssets();
  for (const fs::path& d : {out, out / "data", out / "lib"})
    if (const std::string bad = engine::MakeOutputFolder(d.string()); !bad.empty())
      throw std::runtime_error("raven view: " + bad);
  std::error_code ec;
  for (const char* f : {"index.html", "raven_view.js", "raven_view.css"})
    CopyFile(fs::path(assets.page_dir) / f, out / f);
  CopyFile(assets.three_js, out / "lib" / "three.min.js");
  CopyFile(assets.orbit_controls_js, out / "lib" / "OrbitControls.js");
  // Data of an earlier page of this folder, which the manifest no longer names.
  for (const auto& e : fs::directory_iterator(out / "data", ec))
    if (e.path().filename().string().rfind("run_", 0) == 0) fs::remove(e.path(), ec);

  json manifest;
  manifest["source"] = fs::absolute(in).lexically_normal().string();
  manifest["runs"] = json::array();
  manifest["back"] = nullptr;
  res.kind = fs::is_directory(in) ? ViewKind(o.in_dir) : "";
  manifest["kind"] = res.kind.empty() ? "none" : res.kind;
  try {
    if (!fs::is_directory(in)) {
      throw Problem(o.in_dir + " is not a folder");
    } else if (res.kind.empty()) {
      throw Problem(o.in_dir +
                    ": no timeseries.csv, summary.json, compare.csv or sweep.json here (give a folder that "
                    "`raven run`, `raven compare` or `raven sweep` wrote)");
    } else if (res.kind == "sweep") {
      manifest["sweep"] = SweepJson(in, out, o, &res.problems);
    } else {
      std::vector<std::pair<std::string, fs::path>> runs;
      if (res.kind == "compare") {
        std::vector<std::string> labels;
        manifest["table"] = CompareTable(ReadCsv(in / "compare.csv"), &labels);
        for (const auto& l : labels) {
          std::string sub = l;
          std::replace(sub.begin(), sub.end(), '/', '-');
          runs.emplace_back(l, in / sub);
        }
      } else {
        manifest["back"] = BackLink(in, out);
        const std::string name = fs::absolute(in).lexically_normal().filename().string();
        runs.emplace_back(manifest["back"].is_null() ? name : "sweep point " + name, in);
      }
      json all = json::array();
      for (const auto& [label, dir] : runs) all.push_back(RunJson(dir, label, o, &res.problems));
      const std::vector<double> shift = FailureShifts(all);
      for (size_t k = 0; k < all.size(); ++k) {
        const std::string name = "run_" + std::to_string(k);
        WriteScript(out / "data" / (name + ".js"), name, all[k]);
        manifest["runs"].push_back({{"label", all[k]["label"]},
                                    {"file", "data/" + name + ".js"},
                                    {"name", name},
                                    {"shift", shift[k]},
                                    {"problem", all[k].value("problem", json())}});
      }
    }
  } catch (const Problem& e) {
    res.problems.insert(res.problems.begin(), e.what());
  }
  manifest["problems"] = res.problems;
  WriteScript(out / "data" / "manifest.js", "manifest", manifest);
  res.index_html = (out / "index.html").string();
  return res;
}

}  // namespace raven::worlds
