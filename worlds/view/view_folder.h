// `raven view`: the interactive 3D replay of an output folder, written as a
// folder that a browser opens by itself (file:// or `raven view --serve`):
// index.html, the page's script and style, three.js and its OrbitControls
// (copied from the data folder, where `cmake --install` put Debian's
// libjs-three, else from that package's /usr/share/javascript/three), and
// data/*.js, the runs as `raven.add(...)` calls (a script, not a JSON file
// fetched, so a file:// page loads them too).
//
// A run folder (timeseries.csv, summary.json), a compare folder (compare.csv
// and a folder per run) and a sweep folder (sweep.json, runs.csv) each have
// their page. The time series is decimated to at most `rate_hz` rows per
// second and, for a large swarm, fewer: a budget of vehicle-rows keeps a
// 64-vehicle 30 s run a few MB of script. Its series are base64 of
// little-endian float32 (the page views them as Float32Arrays, parsing no
// number); a collision event carries its class (and the object hit).
#pragma once

#include <string>
#include <vector>

namespace raven::worlds {

struct ViewOptions {
  std::string in_dir;          // the output folder to view
  std::string out_dir;         // the page's folder (default in_dir/view)
  double rate_hz = 30.0;       // at most this many rows per second of the time series
  long long max_rows = 60000;  // at most this many vehicle-rows (vehicles x kept rows) per run
};

struct ViewResult {
  std::string kind;                   // "run", "compare", "sweep"
  std::string index_html;             // out_dir/index.html
  std::vector<std::string> problems;  // what could not be shown, one line each (also shown in the page)
};

// The folder's kind: "run", "compare", "sweep", or "" when it is none of them.
std::string ViewKind(const std::string& dir);

// Writes the page of `o.in_dir` into `o.out_dir`. A folder that is not an
// output folder, or whose files are missing or truncated, still gets a page,
// one that says what is wrong (ViewResult::problems, in the page too); the
// page is never blank. Throws std::runtime_error when the page itself cannot
// be written (no page assets found, the folder not writable).
ViewResult WriteViewFolder(const ViewOptions& o);

// The folder holding index.html, raven_view.js and raven_view.css, and where
// three.min.js and OrbitControls.js are found; throws std::runtime_error
// naming the places looked in.
struct ViewAssets {
  std::string page_dir;           // index.html, raven_view.js, raven_view.css
  std::string three_js;           // three.min.js
  std::string orbit_controls_js;  // OrbitControls.js (non-module, sets THREE.OrbitControls)
};
ViewAssets FindViewAssets();

}  // namespace raven::worlds
