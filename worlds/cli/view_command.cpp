// `raven view`: write the interactive 3D replay page of a run, compare or
// sweep folder (worlds/view/), and optionally serve it on 127.0.0.1.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "engine/log.h"
#include "worlds/cli/commands.h"
#include "worlds/cli/internal/common.h"
#include "worlds/view/serve.h"
#include "worlds/view/view_folder.h"

namespace raven::worlds {
namespace {

namespace fs = std::filesystem;
using cli::Fail;

struct ViewArgs {
  std::string in_dir, out_dir;
  double rate_hz = 30.0;
  bool serve = false;
  int port = 0;
};

// The deepest folder holding both a and b, which the server serves: the
// page and the folder it shows (a sweep's points, its replays) are both in it.
fs::path CommonRoot(const fs::path& a, const fs::path& b) {
  fs::path root;
  auto ia = a.begin(), ib = b.begin();
  for (; ia != a.end() && ib != b.end() && *ia == *ib; ++ia, ++ib) root /= *ia;
  return root.empty() ? fs::path("/") : root;
}

// This process's executable, which flies the sweep's points.
std::string SelfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("raven") : p.string();
}

void RunView(const ViewArgs& a) {
  if (!(a.rate_hz > 0 && a.rate_hz <= 1000)) Fail("--rate: must be in (0, 1000] rows per second", 2);
  if (a.port < 0 || a.port > 65535) Fail("--port: must be 0 (any free port) to 65535", 2);
  // A folder that is not there is a mistyped path: nothing to show, and
  // nothing is created for it.
  std::error_code ec;
  if (!fs::is_directory(a.in_dir, ec))
    Fail(a.in_dir + ": no such folder (give a folder that `raven run`, `raven compare` or `raven sweep` wrote)", 2);
  ViewOptions o;
  o.in_dir = a.in_dir;
  o.out_dir = a.out_dir.empty() ? (fs::path(a.in_dir) / "view").string() : a.out_dir;
  o.rate_hz = a.rate_hz;
  if (const std::string bad = cli::CheckOutDir(o.out_dir); !bad.empty()) Fail(bad, 2);
  for (const char* sub : {"data", "lib"})
    if (const std::string bad = engine::RefuseLinkedFolder((fs::path(o.out_dir) / sub).string()); !bad.empty())
      Fail(bad, 2);
  ViewResult r;
  try {
    r = WriteViewFolder(o);
  } catch (const std::exception& e) {
    Fail(e.what(), 1);
  }
  for (const auto& p : r.problems) std::fprintf(stderr, "raven: error: %s\n", p.c_str());
  std::printf("wrote %s (%s%s)\n", r.index_html.c_str(), r.kind.empty() ? "not an output folder" : r.kind.c_str(),
              r.problems.empty() ? "" : "; the page lists the problems above");
  std::fflush(stdout);
  if (a.serve) {
    const fs::path out = fs::absolute(o.out_dir).lexically_normal();
    const fs::path in = fs::absolute(a.in_dir).lexically_normal();
    ServeOptions so;
    so.root = CommonRoot(out, in).string();
    so.page = fs::relative(out / "index.html", so.root).generic_string();
    if (r.kind == "sweep") {
      so.sweep_dir = in.string();
      so.sweep_page = out.string();
    }
    so.raven_exe = SelfExe();
    so.port = a.port;
    so.on_listening = [](const std::string& url) {
      std::printf("serving %s (127.0.0.1 only; Ctrl-C stops)\n", url.c_str());
      std::fflush(stdout);
    };
    try {
      Serve(so);
    } catch (const std::exception& e) {
      Fail(e.what(), 1);
    }
  }
  if (!r.problems.empty()) throw CLI::RuntimeError(2);
}

}  // namespace

void AddViewCommand(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* v = app.add_subcommand(
      "view",
      "Write the interactive 3D replay of a run, compare or sweep folder: a page a browser opens from disk "
      "(OUT/view/index.html), with its data and three.js, nothing fetched at view time.");
  v->add_option("dir", a->in_dir,
                "Folder written by raven run (timeseries.csv, summary.json), raven compare (compare.csv) "
                "or raven sweep (sweep.json, runs.csv)")
      ->required();
  v->add_option("--out", a->out_dir, "Folder for the page (default DIR/view)");
  v->add_option("--rate", a->rate_hz,
                "At most this many time-series rows per second in the page (default 30; a large swarm gets fewer)");
  v->add_flag("--serve", a->serve,
              "Also serve the page on http://127.0.0.1 (never another interface) until Ctrl-C; on a sweep's "
              "page a click on a point not flown yet flies it (raven run --sweep-point)");
  v->add_option("--port", a->port, "Port for --serve (default 0: any free port; the URL is printed)");
  v->callback([a]() { RunView(*a); });
}

}  // namespace raven::worlds
