#include "render/internal/figure_file.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "engine/log.h"

namespace raven::render::internal {
namespace {

std::string Ending(const std::string& path, size_t n) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return "";
  const std::streamoff size = in.tellg();
  const std::streamoff k = std::min<std::streamoff>(size, static_cast<std::streamoff>(n));
  in.seekg(size - k);
  std::string s(static_cast<size_t>(k), '\0');
  in.read(&s[0], k);
  return in ? s : "";
}

bool Complete(const std::string& file, const std::string& tmp) {
  const std::string ext = std::filesystem::path(file).extension().string();
  if (ext == ".png") {
    static const char kIend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', '\xAE', '\x42', '\x60', '\x82'};
    return Ending(tmp, 12) == std::string(kIend, 12);
  }
  if (ext == ".svg") return Ending(tmp, 64).find("</svg>") != std::string::npos;
  return std::filesystem::file_size(tmp) > 0;
}

}  // namespace

std::string FigureTemp(const std::string& file) {
  const std::string tmp = file + ".partial";
  std::error_code ec;
  std::filesystem::remove(tmp, ec);  // a link is removed itself, its target untouched
  return tmp;
}

void CommitFigure(const std::string& file) {
  const std::string tmp = file + ".partial";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(std::filesystem::symlink_status(tmp, ec)) || !Complete(file, tmp))
    throw engine::WriteError("cannot write " + file + ": gnuplot's file is missing or incomplete");
  if (std::rename(tmp.c_str(), file.c_str()) != 0)
    throw engine::WriteError("cannot write " + file + ": cannot rename " + tmp + ": " + std::strerror(errno));
}

}  // namespace raven::render::internal
