#include "render/internal/text.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <unordered_map>

namespace raven::render::internal {

namespace {

// Where distributions put DejaVu Sans: Debian/Ubuntu (fonts-dejavu-core),
// Fedora, Arch, openSUSE, FreeBSD, Homebrew.
const char* const kFontPlaces[] = {
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",          "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/DejaVuSans.ttf",        "/usr/local/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/local/share/fonts/DejaVuSans.ttf",           "/opt/homebrew/share/fonts/DejaVuSans.ttf",
};

bool IsFile(const std::string& p) {
  std::error_code ec;
  return !p.empty() && std::filesystem::is_regular_file(p, ec);
}

// One FreeType library and face per thread, with its glyphs.
class Face {
 public:
  Face() {
    path_ = FontFile();
    if (FT_Init_FreeType(&lib_)) throw std::runtime_error("FreeType: cannot initialise the library");
    if (const FT_Error e = FT_New_Face(lib_, path_.c_str(), 0, &face_)) {
      FT_Done_FreeType(lib_);
      throw std::runtime_error("cannot load the font " + path_ + " (FreeType error " + std::to_string(e) +
                               "); set RAVEN_FONT to a TrueType file");
    }
  }
  ~Face() {
    FT_Done_Face(face_);
    FT_Done_FreeType(lib_);
  }
  Face(const Face&) = delete;
  Face& operator=(const Face&) = delete;

  const GlyphBitmap& glyph(char32_t c, int px) {
    const uint64_t key = (static_cast<uint64_t>(px) << 32) | static_cast<uint32_t>(c);
    const auto it = glyphs_.find(key);
    if (it != glyphs_.end()) return it->second;
    size(px);
    GlyphBitmap g;
    FT_UInt index = FT_Get_Char_Index(face_, c);
    if (index == 0 && c != 0xFFFD) index = FT_Get_Char_Index(face_, 0xFFFD);  // a missing glyph: the replacement
    if (FT_Load_Glyph(face_, index, FT_LOAD_TARGET_LIGHT) == 0 &&
        FT_Render_Glyph(face_->glyph, FT_RENDER_MODE_NORMAL) == 0) {
      const FT_GlyphSlot s = face_->glyph;
      g.left = s->bitmap_left;
      g.top = s->bitmap_top;
      g.width = static_cast<int>(s->bitmap.width);
      g.rows = static_cast<int>(s->bitmap.rows);
      g.advance = static_cast<int>((s->advance.x + 32) >> 6);
      g.coverage.resize(static_cast<size_t>(g.width) * g.rows);
      for (int r = 0; r < g.rows; ++r)
        for (int x = 0; x < g.width; ++x)
          g.coverage[static_cast<size_t>(r) * g.width + x] = s->bitmap.buffer[r * s->bitmap.pitch + x];
    }
    return glyphs_.emplace(key, std::move(g)).first->second;
  }

  FaceMetrics metrics(int px) {
    const auto it = metrics_.find(px);
    if (it != metrics_.end()) return it->second;
    size(px);
    FaceMetrics m;
    m.ascender = static_cast<int>((face_->size->metrics.ascender + 63) >> 6);
    m.line_height = static_cast<int>((face_->size->metrics.height + 32) >> 6);
    return metrics_.emplace(px, m).first->second;
  }

 private:
  void size(int px) {
    if (px == px_) return;
    if (FT_Set_Pixel_Sizes(face_, 0, static_cast<FT_UInt>(px)))
      throw std::runtime_error("FreeType: cannot size " + path_ + " at " + std::to_string(px) + " px");
    px_ = px;
  }

  std::string path_;
  FT_Library lib_ = nullptr;
  FT_Face face_ = nullptr;
  int px_ = 0;
  std::unordered_map<uint64_t, GlyphBitmap> glyphs_;
  std::map<int, FaceMetrics> metrics_;
};

Face& ThreadFace() {
  thread_local std::unique_ptr<Face> face;
  if (!face) face = std::make_unique<Face>();
  return *face;
}

}  // namespace

std::string FontFile() {
  if (const char* env = std::getenv("RAVEN_FONT"); env && *env) {
    if (IsFile(env)) return env;
    throw std::runtime_error(std::string("font not found: RAVEN_FONT=") + env + " is not a file");
  }
  std::string tried;
#ifdef RAVEN_FONT_FILE
  if (IsFile(RAVEN_FONT_FILE)) return RAVEN_FONT_FILE;
  tried = RAVEN_FONT_FILE;
#endif
  for (const char* p : kFontPlaces) {
    if (IsFile(p)) return p;
    if (tried.find(p) == std::string::npos) tried += (tried.empty() ? "" : ", ") + std::string(p);
  }
  throw std::runtime_error("font not found: no DejaVuSans.ttf at " + tried +
                           " (install fonts-dejavu-core, or set RAVEN_FONT to a TrueType file)");
}

std::vector<char32_t> DecodeUtf8(const std::string& s) {
  std::vector<char32_t> out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size();) {
    const unsigned char b = static_cast<unsigned char>(s[i]);
    int n = b < 0x80 ? 0 : (b >> 5) == 0x6 ? 1 : (b >> 4) == 0xE ? 2 : (b >> 3) == 0x1E ? 3 : -1;
    char32_t c = n == 0 ? b : n == 1 ? (b & 0x1F) : n == 2 ? (b & 0x0F) : (b & 0x07);
    bool ok = n >= 0 && i + n < s.size();  // the whole sequence is there
    for (int k = 1; ok && k <= n; ++k) {
      const unsigned char cb = static_cast<unsigned char>(s[i + k]);
      if ((cb >> 6) != 0x2)
        ok = false;
      else
        c = (c << 6) | (cb & 0x3F);
    }
    if (!ok) {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    out.push_back(c);
    i += static_cast<size_t>(n) + 1;
  }
  return out;
}

const GlyphBitmap& Glyph(char32_t c, int px) { return ThreadFace().glyph(c, px); }
FaceMetrics Metrics(int px) { return ThreadFace().metrics(px); }

}  // namespace raven::render::internal
