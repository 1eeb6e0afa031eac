// The repository stands alone: every file its documents, worlds and
// comments cite is in the tree, and nothing points outside it.
//
// Scanned: every *.md, *.yaml, *.h, *.cpp, *.py and CMakeLists.txt of the
// source tree (build folders and dot-folders left out). A cited path is a
// word ending in .md, .yaml, .h, .cpp, .py or .txt. It must exist when
//   1. it climbs out with ../ (resolved from the citing file's folder: it
//      must stay inside the tree);
//   2. it starts with one of the tree's top-level folders
//      (`vehicles/PHYSICS.md`), from the root or the citing file's folder;
//   3. in a Markdown document, it has any other folder in it; in a document
//      or a world's comments, it is a bare `NAME.md` (from the file's folder
//      or the root);
// and an absolute path in a document (`/home/x/notes.md`) is always wrong.
// Not checked: placeholders (`worlds/x.yaml`, `controllers/xxx.h`,
// `table_tauNNN.md`), the files raven writes (`compare.md`, ...), system
// and library headers (`<sys/wait.h>`: no top-level folder of the tree).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/run_raven.h"

namespace fs = std::filesystem;

namespace {

bool Scanned(const fs::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".md" || ext == ".yaml" || ext == ".h" || ext == ".cpp" || ext == ".py" ||
         p.filename() == "CMakeLists.txt";
}

// A build folder (has a CMakeCache.txt), a dot-folder, or an output folder.
bool Skipped(const fs::path& dir) {
  const std::string name = dir.filename().string();
  return (!name.empty() && name[0] == '.') || name == "out" || fs::exists(dir / "CMakeCache.txt");
}

std::vector<fs::path> Files(const fs::path& root) {
  std::vector<fs::path> out;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    if (it->is_directory() && Skipped(it->path())) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && Scanned(it->path())) out.push_back(it->path());
  }
  return out;
}

// worlds/x.yaml, worlds/tools/X.py, controllers/xxx.h, f16_out/table_tauNNN.md.
bool Placeholder(const std::string& cited) {
  const std::string stem = fs::path(cited).stem().string();
  if (stem.size() == 1) return true;
  if (stem.find("NNN") != std::string::npos) return true;
  return stem.find_first_not_of("xX") == std::string::npos;
}

// Files raven writes into an output folder, named as such in the documents.
const std::set<std::string> kOutputs = {"compare.md", "regions.md", "margin.md", "df.md", "candidates.md"};

struct Problem {
  std::string where, cited, why;
};

}  // namespace

TEST(DocPaths, EveryCitedFileExists) {
  const fs::path root = fs::canonical(raven::testing_cli::Src());
  std::set<std::string> tops;
  for (const auto& e : fs::directory_iterator(root))
    if (e.is_directory() && !Skipped(e.path())) tops.insert(e.path().filename().string());

  // A path: optional ../ steps, then name characters, ending in a cited extension.
  const std::regex word(
      R"((^|[^A-Za-z0-9_./~$-])(/?(?:\.\./)*[A-Za-z0-9_][A-Za-z0-9_./+-]*\.(md|yaml|h|cpp|py|txt))(?![A-Za-z0-9_]))");
  std::vector<Problem> problems;
  int checked = 0;
  for (const fs::path& file : Files(root)) {
    if (file.filename() == "test_doc_paths.cpp") continue;  // this file's examples are meant to fail
    const bool doc = file.extension() == ".md";
    const bool world = file.extension() == ".yaml";
    const fs::path dir = file.parent_path();
    const std::string rel = fs::relative(file, root).string();
    std::ifstream in(file);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      for (std::sregex_iterator m(line.begin(), line.end(), word), end; m != end; ++m) {
        std::string cited = (*m)[2].str();
        const std::string where = rel + ":" + std::to_string(n);
        if (cited[0] == '/') {
          if (doc) problems.push_back({where, cited, "an absolute path, outside the repository"});
          continue;
        }
        // CMakeLists.txt and the other .txt are cited only when they climb out.
        const bool climbs = cited.rfind("../", 0) == 0;
        if (cited.size() > 4 && cited.substr(cited.size() - 4) == ".txt" && !climbs) continue;
        const std::string first = cited.substr(0, cited.find('/'));
        const bool has_dir = cited.find('/') != std::string::npos;
        bool must = false;
        if (climbs) {
          const fs::path resolved = fs::weakly_canonical(dir / cited);
          const std::string r = fs::relative(resolved, root).string();
          if (r.rfind("..", 0) == 0) {
            problems.push_back({where, cited, "outside the repository"});
          } else if (!fs::exists(resolved)) {
            problems.push_back({where, cited, "no such file in the repository"});
          }
          ++checked;
          continue;
        } else if (has_dir && tops.count(first)) {
          must = true;
        } else if (doc && has_dir) {
          must = true;
        } else if ((doc || world) && !has_dir && fs::path(cited).extension() == ".md") {
          must = !kOutputs.count(cited);
        }
        if (!must || Placeholder(cited)) continue;
        ++checked;
        if (!fs::exists(root / cited) && !fs::exists(dir / cited))
          problems.push_back({where, cited, "no such file in the repository"});
      }
    }
  }
  std::ostringstream msg;
  for (const Problem& p : problems) msg << "  " << p.where << ": " << p.cited << ": " << p.why << "\n";
  EXPECT_TRUE(problems.empty()) << problems.size() << " cited paths do not resolve:\n" << msg.str();
  // The scan found the citations at all (a broken pattern would pass silently).
  EXPECT_GT(checked, 200);
}

// The checker itself: a citation of a file outside the tree or of a missing
// file is found (so the test above cannot pass by matching nothing).
TEST(DocPaths, PatternFindsCitations) {
  const std::regex word(
      R"((^|[^A-Za-z0-9_./~$-])(/?(?:\.\./)*[A-Za-z0-9_][A-Za-z0-9_./+-]*\.(md|yaml|h|cpp|py|txt))(?![A-Za-z0-9_]))");
  auto first = [&](const std::string& s) {
    std::smatch m;
    return std::regex_search(s, m, word) ? m[2].str() : std::string();
  };
  EXPECT_EQ(first("see `../../elsewhere/design.md`)"), "../../elsewhere/design.md");
  EXPECT_EQ(first("(vehicles/PHYSICS.md: holding"), "vehicles/PHYSICS.md");
  EXPECT_EQ(first("# needs T/W >= 2 (missing-notes.md); 2.5"), "missing-notes.md");
  EXPECT_EQ(first("from /home/x/seed.txt (tables"), "/home/x/seed.txt");
  EXPECT_EQ(first("#include \"controllers/adaptive.h\""), "controllers/adaptive.h");
  EXPECT_EQ(first("no path here, just text."), "");
}
