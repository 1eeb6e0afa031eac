// The sweep's regions: rows grouped by severity, combination and --set
// value, the share of each group with each class of collision, the arcs of
// theta_fail where they happen (regions.csv, regions.md, summary.json's
// "regions"), and the figure (regions.png).
#include "worlds/experiments/sweep_regions.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "render/plot_compare.h"
#include "render/plot_sweep.h"
#include "worlds/experiments/internal/sweep_figure.h"
#include "worlds/experiments/internal/sweep_format.h"
#include "worlds/experiments/internal/sweep_journal.h"
#include "worlds/experiments/sweep_grid.h"

namespace raven::worlds {
using internal::Cols;
using internal::Fmt;
using internal::NumOr;
namespace {

// A class of outcome counted in the table, and its runs.csv column.
struct RegionClass {
  const char* name;
  int col;
};

std::vector<RegionClass> RegionClasses(const Cols& c) {
  return {{"any", c.collisions},    {"pillar", c.pillar}, {"trailing", c.trailing}, {"leading", c.leading},
          {"opposite", c.opposite}, {"other", c.other},   {"wall", c.wall},         {"failed_down", c.down}};
}

using GroupKey = std::vector<std::string>;  // severity, combination, --set values

// The rows of one severity, combination and --set values (theta and seeds inside).
struct Group {
  GroupKey key;
  long long missions = 0, failed = 0;
  std::vector<long long> hits;
  std::map<int, std::vector<bool>> theta_hit;  // theta index -> per class: any seed hit
  double d_min = INFINITY, tracking = 0, phase_tracking = 0, formation = 0;
  long long n_ok = 0;
};

// The groups and their keys in the order first met.
struct Groups {
  std::map<GroupKey, Group> by_key;
  std::vector<GroupKey> order;
};

// Adds one ok row's hits and metrics to its group.
void AddOkRow(const Cols& c, const std::vector<RegionClass>& classes, const std::map<std::string, int>& theta_index,
              const std::vector<std::string>& f, Group* g) {
  ++g->n_ok;
  const auto ti_it = theta_index.find(f[c.theta]);
  const int ti = ti_it != theta_index.end() ? ti_it->second : -1;
  std::vector<bool>& th = g->theta_hit[ti];
  th.resize(classes.size(), false);
  for (size_t k = 0; k < classes.size(); ++k) {
    const bool hit = NumOr(f[classes[k].col], 0) > 0;
    if (hit) {
      ++g->hits[k];
      th[k] = true;
    }
  }
  g->d_min = std::min(g->d_min, NumOr(f[c.d_min], INFINITY));
  g->tracking += NumOr(f[c.tracking], 0);
  g->phase_tracking += NumOr(f[c.phase_tracking], 0);
  g->formation += NumOr(f[c.formation], 0);
}

Groups GroupRows(const SweepDefinition& d, const Cols& c, const std::vector<RegionClass>& classes,
                 const std::vector<SweepRow>& rows) {
  Groups gs;
  std::map<std::string, int> theta_index;
  for (size_t k = 0; k < d.theta_rad.size(); ++k) theta_index[Fmt(d.theta_rad[k])] = static_cast<int>(k);
  for (const SweepRow& r : rows) {
    const auto& f = r.fields;
    GroupKey key{f[c.severity], f[c.combo]};
    for (int s : c.sets) key.push_back(f[s]);
    auto it = gs.by_key.find(key);
    if (it == gs.by_key.end()) {
      it = gs.by_key.emplace(key, Group{}).first;
      it->second.key = key;
      it->second.hits.assign(classes.size(), 0);
      gs.order.push_back(key);
    }
    Group& g = it->second;
    ++g.missions;
    if (f[c.status] != "ok") {
      ++g.failed;
      continue;
    }
    AddOkRow(c, classes, theta_index, f, &g);
  }
  return gs;
}

// Groups in grid order (severity, then combination, then sets), not text order.
void SortInGridOrder(const SweepDefinition& d, std::vector<GroupKey>* order) {
  auto rank = [&](const GroupKey& k) {
    std::vector<double> r;
    r.push_back(k[0].empty() ? 0 : NumOr(k[0], 0));
    int ci = 0;
    for (size_t i = 0; i < d.combos.size(); ++i)
      if (d.combos[i].label == k[1]) ci = static_cast<int>(i);
    r.push_back(ci);
    for (size_t s = 0; s < d.sets.size(); ++s) {
      const auto& vals = d.sets[s].values;
      r.push_back(static_cast<double>(std::find(vals.begin(), vals.end(), k[2 + s]) - vals.begin()));
    }
    return r;
  };
  std::sort(order->begin(), order->end(), [&](const auto& a, const auto& b) { return rank(a) < rank(b); });
}

using Arcs = std::vector<std::pair<double, double>>;  // [from, to] rad

// Arcs: maximal runs of consecutive theta samples (in angle order) where
// any seed saw the class; a run through the end of a full circle joins the
// run at its start.
class ArcFinder {
 public:
  explicit ArcFinder(const SweepDefinition& d) : theta_(d.theta_rad), by_angle_(d.theta_rad.size()) {
    for (size_t k = 0; k < by_angle_.size(); ++k) by_angle_[k] = static_cast<int>(k);
    std::sort(by_angle_.begin(), by_angle_.end(), [&](int a, int b) { return theta_[a] < theta_[b]; });
    if (by_angle_.size() >= 2) {
      const double step = theta_[by_angle_[1]] - theta_[by_angle_[0]];
      const double gap = theta_[by_angle_.front()] + 2 * M_PI - theta_[by_angle_.back()];
      full_circle_ = std::abs(gap - step) < 1e-6 * std::max(1.0, step) + 1e-9;
    }
  }

  Arcs arcs(const Group& g, size_t cls) const {
    Arcs out;
    const size_t n = by_angle_.size();
    auto hit = [&](size_t k) {
      const auto it = g.theta_hit.find(by_angle_[k]);
      return it != g.theta_hit.end() && it->second.size() > cls && it->second[cls];
    };
    for (size_t k = 0; k < n;) {
      if (!hit(k)) {
        ++k;
        continue;
      }
      size_t e = k;
      while (e + 1 < n && hit(e + 1)) ++e;
      out.push_back({theta_[by_angle_[k]], theta_[by_angle_[e]]});
      k = e + 1;
    }
    if (full_circle_ && out.size() >= 2 && hit(0) && hit(n - 1)) {
      out.front().first = out.back().first;  // the arc wraps through +-pi
      out.pop_back();
    }
    return out;
  }

 private:
  const std::vector<double>& theta_;
  std::vector<int> by_angle_;
  bool full_circle_ = false;
};

std::string CsvHeader(const SweepDefinition& d) {
  std::vector<std::string> head{"loss", "combo"};
  for (const auto& a : d.sets) head.push_back("set:" + a.key);
  for (const char* h : {"class", "missions", "failed", "hits", "share", "arcs_rad"}) head.push_back(h);
  return CsvLine(head) + "\n";
}

std::string MarkdownHeader(const SweepDefinition& d) {
  std::ostringstream md;
  md << "| loss (lambda left) | combo |";
  for (const auto& a : d.sets) md << " " << a.key << " |";
  md << " missions | any collision | pillar | trailing | leading | opposite | other | wall | failed vehicle down "
        "| min d_min m | mean tracking err | mean phase tracking err (6.11) | mean formation err (6.10) |\n|---|---|";
  for (size_t s = 0; s < d.sets.size(); ++s) md << "---|";
  md << "---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  return md.str();
}

// The table as it is written, group by group.
struct RegionText {
  RegionTable t;
  std::string scenario_loss;  // the scenario's own loss, shown where the grid has no --loss ("" if none)
  std::ostringstream md, arcs_md;
};

// A group's percent of loss as the table writes it ("" when the scenario's own).
std::string LossPercent(const std::string& severity) { return Fmt(100 * NumOr(severity, 0), "%.0f"); }

// One class of one group: its regions.csv line, its JSON, its markdown cell
// and, for "any", the group's line of collision arcs.
void AddClass(const SweepDefinition& d, const GroupKey& key, const Group& g, size_t k, const RegionClass& cls,
              const Arcs& a, nlohmann::json* gj, RegionText* out) {
  const double share = g.n_ok ? static_cast<double>(g.hits[k]) / g.n_ok : NAN;
  std::string arcs_txt;
  nlohmann::json aj = nlohmann::json::array();
  for (const auto& [lo, hi] : a) {
    arcs_txt += (arcs_txt.empty() ? "" : ";") + Fmt(lo, "%.4f") + ":" + Fmt(hi, "%.4f");
    aj.push_back({lo, hi});
  }
  std::vector<std::string> line{key[0], key[1]};
  for (size_t s = 0; s < d.sets.size(); ++s) line.push_back(key[2 + s]);
  for (const std::string& x : {std::string(cls.name), std::to_string(g.missions), std::to_string(g.failed),
                               std::to_string(g.hits[k]), Fmt(share, "%.6f"), arcs_txt})
    line.push_back(x);
  out->t.csv += CsvLine(line) + "\n";
  (*gj)["classes"][cls.name] = {{"hits", g.hits[k]},
                                {"share", std::isfinite(share) ? nlohmann::json(share) : nlohmann::json()},
                                {"arcs_rad", aj}};
  out->md << " " << (std::isfinite(share) ? Fmt(100 * share, "%.1f") + "%" : "-") << " |";
  if (k == 0) {
    if (a.empty()) out->arcs_md << " none";
    for (size_t i = 0; i < a.size(); ++i)
      out->arcs_md << (i ? "," : "") << " [" << Fmt(a[i].first, "%.3f") << ", " << Fmt(a[i].second, "%.3f") << "] rad ("
                   << Fmt(a[i].first * 180 / M_PI, "%.0f") << " to " << Fmt(a[i].second * 180 / M_PI, "%.0f")
                   << " deg)";
    out->arcs_md << "\n";
  }
}

// One group: its markdown row, its regions.csv lines and its JSON.
void AddGroup(const SweepDefinition& d, const std::vector<RegionClass>& classes, const ArcFinder& arcs,
              const GroupKey& key, const Group& g, RegionText* out) {
  nlohmann::json gj;
  gj["severity"] = key[0];
  gj["combo"] = key[1];
  for (size_t s = 0; s < d.sets.size(); ++s) gj["set:" + d.sets[s].key] = key[2 + s];
  gj["missions"] = g.missions;
  gj["failed"] = g.failed;
  std::string label = (key[0].empty() ? std::string() : LossPercent(key[0]) + "% loss, ") + key[1];
  for (size_t s = 0; s < d.sets.size(); ++s) label += ", " + d.sets[s].key + "=" + key[2 + s];
  std::ostringstream& md = out->md;
  // The loss and the lambda it leaves; without --loss the scenario's own, said so.
  const std::string loss = key[0].empty() ? out->scenario_loss : key[0];
  md << "| "
     << (loss.empty() ? "-"
                      : LossPercent(loss) + "% (" + Fmt(1.0 - NumOr(loss, 0), "%.2f") + ")" +
                            (key[0].empty() ? ", the scenario's" : ""))
     << " | " << (key[1].empty() ? "-" : key[1]) << " |";
  for (size_t s = 0; s < d.sets.size(); ++s) md << " " << key[2 + s] << " |";
  md << " " << g.missions << (g.failed ? " (" + std::to_string(g.failed) + " failed)" : "") << " |";
  out->arcs_md << "- " << label << ":";
  for (size_t k = 0; k < classes.size(); ++k) AddClass(d, key, g, k, classes[k], arcs.arcs(g, k), &gj, out);
  md << " " << (std::isfinite(g.d_min) ? Fmt(g.d_min, "%.3f") : "-") << " | "
     << (g.n_ok ? Fmt(g.tracking / g.n_ok, "%.3f") : "-") << " | "
     << (g.n_ok ? Fmt(g.phase_tracking / g.n_ok, "%.3f") : "-") << " | "
     << (g.n_ok ? Fmt(g.formation / g.n_ok, "%.3f") : "-") << " |\n";
  if (g.n_ok) {
    gj["mean_tracking_error"] = g.tracking / g.n_ok;
    gj["mean_phase_tracking_error"] = g.phase_tracking / g.n_ok;
    gj["mean_formation_error"] = g.formation / g.n_ok;
  }
  out->t.json.push_back(gj);
}

}  // namespace

RegionTable ComputeRegions(const SweepDefinition& d, const std::vector<SweepRow>& rows) {
  const Cols c = internal::FindCols(RunColumns(d));
  const std::vector<RegionClass> classes = RegionClasses(c);
  Groups groups = GroupRows(d, c, classes, rows);
  SortInGridOrder(d, &groups.order);
  const ArcFinder arcs(d);
  RegionText out;
  if (d.severity.empty()) out.scenario_loss = ScenarioLossText(d);
  out.t.csv = CsvHeader(d);
  out.md << MarkdownHeader(d);
  out.t.json = nlohmann::json::array();
  for (const auto& key : groups.order) AddGroup(d, classes, arcs, key, groups.by_key.at(key), &out);
  out.t.markdown = out.md.str();
  if (!d.theta_rad.empty())
    out.t.markdown +=
        "\nCollision arcs of theta_fail (any class; samples where any seed collided):\n" + out.arcs_md.str();
  return out.t;
}

namespace internal {

// A panel's title: its loss (and --set values), from its key (the loss
// field, then the set fields).
static std::string PanelTitle(const SweepDefinition& d, const std::vector<std::string>& key, const std::string& own) {
  std::string title =
      key[0].empty()
          ? (own.empty() ? std::string("scenario's failure")
                         : "scenario's failure, " + Fmt(100 * NumOr(own, 0), "%.0f") +
                               "% loss (lambda = " + Fmt(1.0 - NumOr(own, 0), "%.2f") + " left)")
          : Fmt(100 * NumOr(key[0], 0), "%.0f") + "% loss (lambda = " + Fmt(1.0 - NumOr(key[0], 0), "%.2f") + " left)";
  for (size_t s = 0; s < d.sets.size(); ++s) title += ", " + d.sets[s].key + " = " + key[1 + s];
  return title;
}

std::vector<std::string> PlotRegionsFigure(const SweepDefinition& d, const std::vector<SweepRow>& rows,
                                           const std::string& png) {
  const Cols c = internal::FindCols(RunColumns(d));
  std::vector<render::RegionPanel> panels;
  std::map<std::vector<std::string>, size_t> panel_of;
  const std::string own = d.severity.empty() ? ScenarioLossText(d) : "";
  for (const SweepRow& r : rows) {
    const auto& f = r.fields;
    std::vector<std::string> key{f[c.severity]};
    for (int s : c.sets) key.push_back(f[s]);
    if (!panel_of.count(key)) {
      render::RegionPanel p;
      p.title = PanelTitle(d, key, own);
      for (const auto& cb : d.combos) p.rings.push_back(render::RegionRing{cb.label, {}, 0, 0, {}});
      if (d.combos.empty()) p.rings.push_back(render::RegionRing{"scenario", {}, 0, 0, {}});
      panel_of[key] = panels.size();
      panels.push_back(p);
    }
    render::RegionPanel& p = panels[panel_of[key]];
    size_t ring = 0;
    for (size_t k = 0; k < d.combos.size(); ++k)
      if (d.combos[k].label == f[c.combo]) ring = k;
    if (f[c.status] != "ok") continue;
    const double th = NumOr(f[c.theta], NAN);
    for (const auto& [cls, col] : std::vector<std::pair<std::string, int>>{{"pillar", c.pillar},
                                                                           {"trailing", c.trailing},
                                                                           {"leading", c.leading},
                                                                           {"opposite", c.opposite},
                                                                           {"other", c.other},
                                                                           {"wall", c.wall},
                                                                           {"failed vehicle down", c.down}})
      if (NumOr(f[col], 0) > 0) p.rings[ring].marks.push_back({th, cls});
    p.rings[ring].sampled.push_back(th);
    // The share printed by the ring is regions.md's "any collision".
    ++p.rings[ring].missions;
    p.rings[ring].collided += NumOr(f[c.collisions], 0) > 0;
  }
  return render::PlotRegions(panels, png);
}

std::vector<std::string> PlotSweepCurvesFigure(const SweepDefinition& d, const std::vector<SweepRow>& rows,
                                               const std::string& title, const std::string& png) {
  const std::vector<std::string> names = RunColumns(d);
  const Cols c = internal::FindCols(names);
  int departure = -1;
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == "departure_radius_m") departure = static_cast<int>(i);
  std::vector<render::SweepCurvePanel> panels;
  std::map<std::vector<std::string>, size_t> panel_of;
  const std::string own = d.severity.empty() ? ScenarioLossText(d) : "";
  for (const SweepRow& r : rows) {
    const auto& f = r.fields;
    std::vector<std::string> key{f[c.severity]};
    for (int s : c.sets) key.push_back(f[s]);
    if (!panel_of.count(key)) {
      render::SweepCurvePanel p;
      p.title = PanelTitle(d, key, own);
      for (const auto& cb : d.combos) p.curves.push_back(render::SweepCurve{cb.label, {}});
      if (d.combos.empty()) p.curves.push_back(render::SweepCurve{"scenario", {}});
      panel_of[key] = panels.size();
      panels.push_back(p);
    }
    render::SweepCurvePanel& p = panels[panel_of[key]];
    size_t curve = 0;
    for (size_t k = 0; k < d.combos.size(); ++k)
      if (d.combos[k].label == f[c.combo]) curve = k;
    render::SweepCurvePoint pt;
    pt.theta_rad = NumOr(f[c.theta], NAN);
    pt.ok = f[c.status] == "ok";
    if (pt.ok) {
      pt.d_min_m = NumOr(f[c.d_min], NAN);
      pt.departure_m = departure >= 0 ? NumOr(f[departure], NAN) : NAN;
      // The first class collided with, in the rings' order; else the failed vehicle down.
      for (const auto& [cls, col] : std::vector<std::pair<std::string, int>>{{"pillar", c.pillar},
                                                                             {"trailing", c.trailing},
                                                                             {"leading", c.leading},
                                                                             {"opposite", c.opposite},
                                                                             {"other", c.other},
                                                                             {"wall", c.wall}})
        if (pt.cls.empty() && NumOr(f[col], 0) > 0) pt.cls = cls;
      if (pt.cls.empty() && NumOr(f[c.down], 0) > 0) pt.cls = "failed vehicle down";
    }
    if (std::isfinite(pt.theta_rad)) p.curves[curve].points.push_back(pt);
  }
  if (d.theta_rad.empty())
    throw std::runtime_error("the sweep has no --theta-fail axis: nothing to draw against theta_fail");
  return render::PlotSweepCurves(panels, title, png);
}

}  // namespace internal
}  // namespace raven::worlds
