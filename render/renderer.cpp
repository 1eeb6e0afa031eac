#define GL_GLEXT_PROTOTYPES 1
#include "render/renderer.h"
#include "engine/cores.h"
#include "engine/format.h"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace raven::render {

Rgb VehiclePalette(int i) {
  static const Rgb kColours[] = {
      {0.20f, 0.50f, 1.00f},  // blue
      {0.20f, 0.80f, 0.30f},  // green
      {0.80f, 0.35f, 0.90f},  // violet
      {0.10f, 0.80f, 0.85f},  // cyan
      {1.00f, 0.62f, 0.10f},  // orange
      {0.95f, 0.90f, 0.25f},  // yellow
      {0.55f, 0.55f, 1.00f},  // lavender
      {0.60f, 0.85f, 0.45f},  // lime
  };
  constexpr int n = sizeof(kColours) / sizeof(kColours[0]);
  return kColours[((i % n) + n) % n];
}

std::string VehiclePaletteHex(int i) {
  const Rgb c = VehiclePalette(i);
  char b[8];
  auto byte = [](float x) { return static_cast<int>(std::lround(std::clamp(x, 0.0f, 1.0f) * 255.0f)); };
  std::snprintf(b, sizeof b, "#%02x%02x%02x", byte(c.x()), byte(c.y()), byte(c.z()));
  return b;
}

std::array<Eigen::Vector3d, 4> PlusHubs(double arm_m) {
  return {Eigen::Vector3d(arm_m, 0, 0), Eigen::Vector3d(0, arm_m, 0), Eigen::Vector3d(-arm_m, 0, 0),
          Eigen::Vector3d(0, -arm_m, 0)};
}

namespace {

constexpr int kSegments = 40;
// The key light's direction (toward the light), in world coordinates.
const Eigen::Vector3d kKeyLight(0.35, -0.25, 1.0);

void Colour(const Rgb& c, float a = 1.0f) { glColor4f(c[0], c[1], c[2], a); }

// Which surface each pixel shows, kept in the alpha channel for the edge
// filter (AntiAliasing::kFxaa): it smooths only where the id changes, i.e.
// on the outlines of surfaces, never along lines (already drawn smooth) or
// inside a surface. An opaque surface carries its id as its colour's alpha
// (blending is off for it); a translucent one writes it through the
// constant blend colour (glBlendFuncSeparate below), its colour keeping its
// own alpha; lines leave alpha alone (glColorMask). The RGB of a frame is
// the same with or without the ids. Ids run 1..255 and wrap; 0 is the
// background.
struct SurfaceIds {
  int last = 0;
  float next() {
    last = last % 255 + 1;
    return last / 255.0f;
  }
  // For the translucent surface drawn next.
  void next_blended() { glBlendColor(0.0f, 0.0f, 0.0f, next()); }
};
void LinesKeepIds(bool keep) { glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, keep ? GL_FALSE : GL_TRUE); }

// Unit cylinder: radius 1, z in [0, 1], with caps.
void EmitCylinder() {
  glBegin(GL_QUAD_STRIP);
  for (int i = 0; i <= kSegments; ++i) {
    const double a = 2.0 * M_PI * i / kSegments, c = std::cos(a), s = std::sin(a);
    glNormal3d(c, s, 0);
    glVertex3d(c, s, 1);
    glVertex3d(c, s, 0);
  }
  glEnd();
  for (int cap = 0; cap < 2; ++cap) {
    const double z = cap ? 1.0 : 0.0;
    glBegin(GL_TRIANGLE_FAN);
    glNormal3d(0, 0, cap ? 1 : -1);
    glVertex3d(0, 0, z);
    for (int i = 0; i <= kSegments; ++i) {
      const double a = 2.0 * M_PI * (cap ? i : kSegments - i) / kSegments;
      glVertex3d(std::cos(a), std::sin(a), z);
    }
    glEnd();
  }
}

// Unit cube centred on the origin.
void EmitCube() {
  static const float n[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  glBegin(GL_QUADS);
  for (int f = 0; f < 6; ++f) {
    const Eigen::Vector3f N(n[f][0], n[f][1], n[f][2]);
    // Two axes spanning the face, ordered counter-clockwise seen from outside.
    Eigen::Vector3f u = (std::abs(N.z()) > 0.5f) ? Eigen::Vector3f(1, 0, 0) : Eigen::Vector3f(0, 0, 1);
    Eigen::Vector3f v = N.cross(u);
    glNormal3f(N.x(), N.y(), N.z());
    const Eigen::Vector3f c = 0.5f * N;
    const Eigen::Vector3f p[4] = {c - 0.5f * u - 0.5f * v, c + 0.5f * u - 0.5f * v, c + 0.5f * u + 0.5f * v,
                                  c - 0.5f * u + 0.5f * v};
    // Make the winding counter-clockwise about N.
    const bool ccw = (p[1] - p[0]).cross(p[2] - p[1]).dot(N) > 0;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3f& q = p[ccw ? k : 3 - k];
      glVertex3f(q.x(), q.y(), q.z());
    }
  }
  glEnd();
}

void EmitCircle() {
  glBegin(GL_LINE_LOOP);
  for (int i = 0; i < kSegments; ++i) {
    const double a = 2.0 * M_PI * i / kSegments;
    glVertex3d(std::cos(a), std::sin(a), 0);
  }
  glEnd();
}

void EmitDisk() {
  glBegin(GL_TRIANGLE_FAN);
  glNormal3d(0, 0, 1);
  glVertex3d(0, 0, 0);
  for (int i = 0; i <= kSegments; ++i) {
    const double a = 2.0 * M_PI * i / kSegments;
    glVertex3d(std::cos(a), std::sin(a), 0);
  }
  glEnd();
}

Eigen::Matrix4d Pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = q.normalized().toRotationMatrix();
  m.block<3, 1>(0, 3) = p;
  return m;
}

}  // namespace

struct Renderer::Impl {
  OSMesaContext ctx = nullptr;
  std::vector<uint8_t> buffer;  // OSMesa's colour buffer, bottom row first
  GLuint fbo = 0, colour_rb = 0, depth_rb = 0;
  int samples = 0;
  int filter_threads = 1;  // for the FXAA filter: the cores this process may use
  GLuint list_cylinder = 0, list_cube = 0, list_circle = 0, list_disk = 0;
  Image image;
  int w = 0, h = 0;

  void make_current() {
    // Re-binding the buffer every frame would make Mesa rebuild its framebuffer.
    if (OSMesaGetCurrentContext() == ctx) return;
    if (!OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, w, h))
      throw std::runtime_error("OSMesaMakeCurrent failed");
  }
  // The first and the last pass of a frame (Renderer::render).
  void begin_frame(const Palette& pal, const Camera& camera) const;
  void read_back(AntiAliasing aa);
};

Renderer::Renderer(const RendererOptions& opts) : opts_(opts), impl_(std::make_unique<Impl>()) {
  if (opts.width <= 0 || opts.height <= 0 || opts.width > 8192 || opts.height > 8192)
    throw std::runtime_error("frame size must be between 1x1 and 8192x8192");
  Impl& m = *impl_;
  m.w = opts.width;
  m.h = opts.height;
  m.buffer.assign(static_cast<size_t>(m.w) * m.h * 4, 0);
  m.image = Image(m.w, m.h);
  m.filter_threads = engine::CoresAvailable();
  m.ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (!m.ctx) throw std::runtime_error("OSMesaCreateContextExt failed (is libOSMesa installed?)");
  if (!OSMesaMakeCurrent(m.ctx, m.buffer.data(), GL_UNSIGNED_BYTE, m.w, m.h))
    throw std::runtime_error("OSMesaMakeCurrent failed");
  OSMesaPixelStore(OSMESA_Y_UP, 1);  // row 0 is the bottom row, as GL has it

  // A multisampled framebuffer, resolved into OSMesa's buffer after each frame.
  if (opts.aa == AntiAliasing::kMsaa && opts.samples > 0) {
    GLint max_samples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    const int s = std::min<int>(opts.samples, max_samples);
    if (s > 0) {
      glGenFramebuffers(1, &m.fbo);
      glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
      glGenRenderbuffers(1, &m.colour_rb);
      glBindRenderbuffer(GL_RENDERBUFFER, m.colour_rb);
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, s, GL_RGBA8, m.w, m.h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m.colour_rb);
      glGenRenderbuffers(1, &m.depth_rb);
      glBindRenderbuffer(GL_RENDERBUFFER, m.depth_rb);
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, s, GL_DEPTH_COMPONENT24, m.w, m.h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m.depth_rb);
      if (glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE) {
        glGetIntegerv(GL_SAMPLES, &m.samples);
      } else {
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glDeleteFramebuffers(1, &m.fbo);
        glDeleteRenderbuffers(1, &m.colour_rb);
        glDeleteRenderbuffers(1, &m.depth_rb);
        m.fbo = m.colour_rb = m.depth_rb = 0;
        m.samples = 0;
      }
      glBindFramebuffer(GL_FRAMEBUFFER, 0);
    }
  }

  auto make_list = [](void (*emit)()) {
    const GLuint l = glGenLists(1);
    glNewList(l, GL_COMPILE);
    emit();
    glEndList();
    return l;
  };
  m.list_cylinder = make_list(&EmitCylinder);
  m.list_cube = make_list(&EmitCube);
  m.list_circle = make_list(&EmitCircle);
  m.list_disk = make_list(&EmitDisk);
}

Renderer::~Renderer() {
  if (impl_ && impl_->ctx) OSMesaDestroyContext(impl_->ctx);
}

int Renderer::samples() const { return impl_->samples; }

std::string Renderer::gl_renderer() const {
  impl_->make_current();
  const GLubyte* s = glGetString(GL_RENDERER);
  return s ? reinterpret_cast<const char*>(s) : "";
}

namespace {

struct Draw {
  GLuint cylinder, cube, circle, disk;
  void box(const Eigen::Vector3d& c, const Eigen::Vector3d& size) const {
    glPushMatrix();
    glTranslated(c.x(), c.y(), c.z());
    glScaled(size.x(), size.y(), size.z());
    glCallList(cube);
    glPopMatrix();
  }
  // Vertical cylinder with its base centre at b.
  void cyl(const Eigen::Vector3d& b, double r, double h) const {
    glPushMatrix();
    glTranslated(b.x(), b.y(), b.z());
    glScaled(r, r, h);
    glCallList(cylinder);
    glPopMatrix();
  }
  void flat(GLuint list, const Eigen::Vector3d& c, double r) const {
    glPushMatrix();
    glTranslated(c.x(), c.y(), c.z());
    glScaled(r, r, r);
    glCallList(list);
    glPopMatrix();
  }
};

Rgb Lighten(const Rgb& c, float k) { return c + k * (Rgb::Ones() - c); }

using engine::Fixed;

// The planar projection onto the floor plane z = z0 along the key light.
Eigen::Matrix4d ShadowMatrix(double z0) {
  const Eigen::Vector3d& L = kKeyLight;
  Eigen::Matrix4d S = Eigen::Matrix4d::Identity();
  S(0, 2) = -L.x() / L.z();
  S(0, 3) = L.x() / L.z() * z0;
  S(1, 2) = -L.y() / L.z();
  S(1, 3) = L.y() / L.z() * z0;
  S(2, 2) = 0.0;
  S(2, 3) = z0;
  return S;
}

// How far the vehicle reaches from its centre: hub plus rotor [m].
double Reach(const VehicleGeom& g) {
  double r = 0.0;
  for (const auto& h : g.hubs_B) r = std::max(r, h.head<2>().norm());
  return r + g.rotor_radius_m;
}

// The body, arms and rotor disks as flat shapes (for the drop shadow).
void EmitSilhouette(const Draw& d, const VehicleGeom& g) {
  const double bh = std::max(0.02, 0.6 * g.body_height_m);
  const double bw = std::max(0.06, 0.6 * g.arm_m);
  d.box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(bw, bw, bh));
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d hub = g.hubs_B[k];
    const double len = hub.norm();
    const Eigen::Vector3d size =
        std::abs(hub.x()) > std::abs(hub.y()) ? Eigen::Vector3d(len, 0.022, 0.018) : Eigen::Vector3d(0.022, len, 0.018);
    d.box(0.5 * hub, size);
    d.flat(d.disk, hub + Eigen::Vector3d(0, 0, 0.032), g.rotor_radius_m);
  }
}

}  // namespace

Eigen::Vector3d ShadowOnFloor(const Eigen::Vector3d& p_W) {
  const Eigen::Vector4d q = ShadowMatrix(0.0) * p_W.homogeneous();
  return q.head<3>();
}

double AltitudeM(const VehicleGeom& g, const VehicleFrame& v) {
  return std::max(0.0, v.p_W.z() - 0.5 * g.body_height_m);
}

std::string AltitudeLabel(const VehicleGeom& g, const VehicleFrame& v) {
  std::string l = g.name + " " + Fixed(AltitudeM(g, v), 1) + " m";
  if (v.crashed)
    l += " crashed";
  else if (v.down)
    l += " down";
  return l;
}

double ScaleBarM(double px_per_m, int width) {
  static const double kSteps[] = {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100};
  constexpr int n = sizeof(kSteps) / sizeof(kSteps[0]);
  int k = 6;  // 1 m
  const double min_px = 24.0, max_px = std::max(min_px, width / 4.0);
  while (k + 1 < n && kSteps[k] * px_per_m < min_px) ++k;
  while (k > 0 && kSteps[k] * px_per_m > max_px) --k;
  return kSteps[k];
}

int OverlayFontPx(int height) { return std::max(11, static_cast<int>(std::lround(height / 40.0))); }

namespace {

// The specular colour of the vehicles' bodies, and black (no light of a kind).
const GLfloat kSpecular[4] = {0.25f, 0.25f, 0.25f, 1.0f};
const GLfloat kBlack[4] = {0, 0, 0, 1};

// What the passes of one frame read, and the surface ids they hand out.
struct Pass {
  const Scene& scene;
  const FrameState& state;
  const Camera& camera;
  const Palette& pal;
  const Draw& d;
  SurfaceIds& ids;
  double px_scale;  // line widths follow the frame height
  size_t nv;        // vehicles with both a geometry and a frame
  double hx, hy;    // half the room's x and y extent [m]
};

// A vehicle's colour, darkened when it is down or crashed.
Rgb BaseColour(const VehicleGeom& g, const VehicleFrame& v) {
  return (v.crashed || v.down) ? (0.45f * g.colour).eval() : g.colour;
}

// One key light from above and to the side (set in world coordinates) and a weak fill.
void SetUpLights() {
  const GLfloat key_dir[4] = {static_cast<GLfloat>(kKeyLight.x()), static_cast<GLfloat>(kKeyLight.y()),
                              static_cast<GLfloat>(kKeyLight.z()), 0.0f};
  const GLfloat fill_dir[4] = {-0.5f, 0.6f, 0.3f, 0.0f};
  const GLfloat ambient[4] = {0.30f, 0.30f, 0.30f, 1.0f};
  const GLfloat key[4] = {0.72f, 0.72f, 0.70f, 1.0f};
  const GLfloat fill[4] = {0.18f, 0.18f, 0.20f, 1.0f};
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, ambient);
  glLightfv(GL_LIGHT0, GL_POSITION, key_dir);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, key);
  glLightfv(GL_LIGHT0, GL_SPECULAR, kSpecular);
  glLightfv(GL_LIGHT0, GL_AMBIENT, kBlack);
  glLightfv(GL_LIGHT1, GL_POSITION, fill_dir);
  glLightfv(GL_LIGHT1, GL_DIFFUSE, fill);
  glLightfv(GL_LIGHT1, GL_SPECULAR, kBlack);
  glLightfv(GL_LIGHT1, GL_AMBIENT, kBlack);
  glEnable(GL_LIGHT0);
  glEnable(GL_LIGHT1);
  glEnable(GL_NORMALIZE);
  glEnable(GL_COLOR_MATERIAL);
  glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, kBlack);
  glShadeModel(GL_SMOOTH);
}

// Floor, with a polygon offset so the grid lines lie cleanly on it.
void DrawFloor(const Pass& p) {
  glEnable(GL_LIGHTING);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(1.0f, 1.0f);
  Colour(p.pal.floor, p.ids.next());
  glBegin(GL_QUADS);
  glNormal3d(0, 0, 1);
  glVertex3d(-p.hx, -p.hy, 0);
  glVertex3d(p.hx, -p.hy, 0);
  glVertex3d(p.hx, p.hy, 0);
  glVertex3d(-p.hx, p.hy, 0);
  glEnd();
  glDisable(GL_POLYGON_OFFSET_FILL);
}

// The floor grid, every 0.5 m and stronger every 1 m. With one sample per
// pixel the lines are drawn smooth, which needs blending: without it their
// coverage is written opaque and they come out about a pixel wider than
// they are (alpha is 1 otherwise, so blending changes nothing under
// multisampling).
void DrawGrid(const Pass& p) {
  const double hx = p.hx, hy = p.hy;
  glDisable(GL_LIGHTING);
  glEnable(GL_BLEND);
  LinesKeepIds(true);
  for (int major = 0; major < 2; ++major) {
    const double step = major ? 1.0 : 0.5;
    glLineWidth(static_cast<float>((major ? 1.6 : 1.0) * p.px_scale));
    Colour(major ? p.pal.grid : (0.5f * (p.pal.grid + p.pal.floor)).eval());
    glBegin(GL_LINES);
    for (double x = -std::floor(hx / step) * step; x <= hx + 1e-9; x += step) {
      if (!major && std::abs(std::remainder(x, 1.0)) < 1e-9) continue;
      glVertex3d(x, -hy, 0);
      glVertex3d(x, hy, 0);
    }
    for (double y = -std::floor(hy / step) * step; y <= hy + 1e-9; y += step) {
      if (!major && std::abs(std::remainder(y, 1.0)) < 1e-9) continue;
      glVertex3d(-hx, y, 0);
      glVertex3d(hx, y, 0);
    }
    glEnd();
  }
  LinesKeepIds(false);
  glDisable(GL_BLEND);
  glEnable(GL_LIGHTING);
}

// Walls: only those not behind the camera, so the room stays open to view.
void DrawWalls(const Pass& p) {
  if (!p.scene.walls) return;
  const Eigen::Vector3d R = p.scene.room_m;
  const double hx = p.hx, hy = p.hy;
  const double t = 0.06;
  const Eigen::Vector3d look = p.camera.target_W - p.camera.eye_W;
  struct W {
    Eigen::Vector3d n_in, c, size;
  } walls[4] = {
      {{1, 0, 0}, {-hx - t / 2, 0, R.z() / 2}, {t, R.y() + 2 * t, R.z()}},
      {{-1, 0, 0}, {hx + t / 2, 0, R.z() / 2}, {t, R.y() + 2 * t, R.z()}},
      {{0, 1, 0}, {0, -hy - t / 2, R.z() / 2}, {R.x(), t, R.z()}},
      {{0, -1, 0}, {0, hy + t / 2, R.z() / 2}, {R.x(), t, R.z()}},
  };
  for (const W& w : walls)
    if (look.normalized().dot(w.n_in) <= 1e-6) {
      Colour(p.pal.wall, p.ids.next());
      p.d.box(w.c, w.size);
    }
}

void DrawObstacles(const Pass& p) {
  for (const ObstacleGeom& o : p.scene.obstacles) {
    if (o.type == ObstacleGeom::Type::kPillar) {
      Colour(p.pal.pillar, p.ids.next());
      p.d.cyl(o.position_m, o.radius_m, o.height_m);
    } else {
      Colour(p.pal.box, p.ids.next());
      p.d.box(o.position_m, o.size_m);
    }
  }
}

// The opaque parts of the vehicles: body, arms, motors (a failed rotor's motor is red).
void DrawVehicleBodies(const Pass& p) {
  for (size_t i = 0; i < p.nv; ++i) {
    const VehicleGeom& g = p.scene.vehicles[i];
    const VehicleFrame& v = p.state.vehicles[i];
    const Rgb base = BaseColour(g, v);
    glPushMatrix();
    const Eigen::Matrix4d T = Pose(v.p_W, v.q_WB);
    glMultMatrixd(T.data());
    const double bh = std::max(0.02, 0.6 * g.body_height_m);
    const double bw = std::max(0.06, 0.6 * g.arm_m);
    glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, kSpecular);
    glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, 40.0f);
    Colour(base, p.ids.next());
    p.d.box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(bw, bw, bh));
    Colour(0.75f * base, p.ids.next());
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d hub = g.hubs_B[k];
      const Eigen::Vector3d mid = 0.5 * hub;
      const double len = hub.norm();
      const Eigen::Vector3d size = std::abs(hub.x()) > std::abs(hub.y()) ? Eigen::Vector3d(len, 0.022, 0.018)
                                                                         : Eigen::Vector3d(0.022, len, 0.018);
      p.d.box(mid, size);
    }
    for (int k = 0; k < 4; ++k) {
      const bool failed = v.lambda[k] < 1.0;
      Colour(failed ? p.pal.failed_rotor : Rgb(0.18f, 0.18f, 0.2f), p.ids.next());
      p.d.cyl(g.hubs_B[k] - Eigen::Vector3d(0, 0, 0.01), 0.02, 0.04);
    }
    glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, kBlack);
    glPopMatrix();
  }
}

// Drop shadows: each vehicle flattened onto the floor along the key light,
// so a shadow lies further from its vehicle the higher it flies and right
// under one on the floor. Every shadow fragment lies in the one plane
// z = 3 mm: with GL_LESS and depth writes on, a floor pixel is darkened
// once however the shadows (and a vehicle's own parts) overlap. Clipped to
// the floor.
void DrawShadows(const Pass& p) {
  const Eigen::Matrix4d S = ShadowMatrix(0.003);
  const GLdouble planes[4][4] = {{1, 0, 0, p.hx}, {-1, 0, 0, p.hx}, {0, 1, 0, p.hy}, {0, -1, 0, p.hy}};
  for (int k = 0; k < 4; ++k) {
    glClipPlane(GL_CLIP_PLANE0 + k, planes[k]);
    glEnable(GL_CLIP_PLANE0 + k);
  }
  glDisable(GL_LIGHTING);
  glDisable(GL_CULL_FACE);
  glEnable(GL_BLEND);
  glDepthFunc(GL_LESS);
  Colour(p.pal.shadow, 0.38f);
  p.ids.next_blended();  // one for all shadows: they darken the floor once where they overlap
  for (size_t i = 0; i < p.nv; ++i) {
    glPushMatrix();
    glMultMatrixd(S.data());
    const Eigen::Matrix4d T = Pose(p.state.vehicles[i].p_W, p.state.vehicles[i].q_WB);
    glMultMatrixd(T.data());
    EmitSilhouette(p.d, p.scene.vehicles[i]);
    glPopMatrix();
  }
  glDepthFunc(GL_LEQUAL);
  for (int k = 0; k < 4; ++k) glDisable(GL_CLIP_PLANE0 + k);
  glDisable(GL_BLEND);
  glEnable(GL_CULL_FACE);
  glEnable(GL_LIGHTING);
}

// The first translucent things: each vehicle's trail, fading toward its
// oldest point, and its commanded waypoint (a ring and a cross, with a drop
// line to the floor). Leaves blending on, depth writes, lighting and culling
// off for the translucent passes after it.
void DrawTrailsAndCommands(const Pass& p) {
  glEnable(GL_BLEND);
  glDepthMask(GL_FALSE);
  glDisable(GL_LIGHTING);
  glDisable(GL_CULL_FACE);
  LinesKeepIds(true);
  for (size_t i = 0; i < p.nv; ++i) {
    const VehicleGeom& g = p.scene.vehicles[i];
    const VehicleFrame& v = p.state.vehicles[i];
    if (v.trail_W.size() >= 2) {
      glLineWidth(static_cast<float>(2.5 * p.px_scale));
      glBegin(GL_LINE_STRIP);
      const double n = static_cast<double>(v.trail_W.size() - 1);
      for (size_t k = 0; k < v.trail_W.size(); ++k) {
        Colour(Lighten(g.colour, 0.2f), static_cast<float>(0.9 * std::pow(k / n, 1.5)));
        glVertex3d(v.trail_W[k].x(), v.trail_W[k].y(), v.trail_W[k].z());
      }
      glEnd();
    }
    if (v.show_command) {
      const Eigen::Vector3d c = v.command_W;
      glLineWidth(static_cast<float>(2.0 * p.px_scale));
      Colour(Lighten(g.colour, 0.5f), 0.95f);
      p.d.flat(p.d.circle, c, 0.12);
      const double s = 0.07;
      glBegin(GL_LINES);
      glVertex3d(c.x() - s, c.y(), c.z());
      glVertex3d(c.x() + s, c.y(), c.z());
      glVertex3d(c.x(), c.y() - s, c.z());
      glVertex3d(c.x(), c.y() + s, c.z());
      glVertex3d(c.x(), c.y(), c.z() - s);
      glVertex3d(c.x(), c.y(), c.z() + s);
      glEnd();
      glLineWidth(static_cast<float>(1.0 * p.px_scale));
      Colour(Lighten(g.colour, 0.5f), 0.35f);
      glBegin(GL_LINES);
      glVertex3d(c.x(), c.y(), c.z());
      glVertex3d(c.x(), c.y(), 0.0);
      glEnd();
    }
  }
  LinesKeepIds(false);
}

// Rotor disks, translucent and lit, in the body frame; a failed rotor's is red.
void DrawRotorDisks(const Pass& p) {
  glEnable(GL_LIGHTING);
  for (size_t i = 0; i < p.nv; ++i) {
    const VehicleGeom& g = p.scene.vehicles[i];
    const VehicleFrame& v = p.state.vehicles[i];
    const Rgb base = BaseColour(g, v);
    glPushMatrix();
    const Eigen::Matrix4d T = Pose(v.p_W, v.q_WB);
    glMultMatrixd(T.data());
    for (int k = 0; k < 4; ++k) {
      const bool failed = v.lambda[k] < 1.0;
      if (failed)
        Colour(p.pal.failed_rotor, 0.85f);
      else
        Colour(Lighten(base, 0.35f), 0.45f);
      p.ids.next_blended();
      p.d.flat(p.d.disk, g.hubs_B[k] + Eigen::Vector3d(0, 0, 0.032), g.rotor_radius_m);
    }
    glPopMatrix();
  }
  glDisable(GL_LIGHTING);
}

// Over everything (no depth test), so nothing hides them: a ring and cross
// where a collision or a crash happened, fading, and a cross over each
// vehicle that is down. Ends the translucent passes: depth test and writes
// back on, blending off.
void DrawMarks(const Pass& p) {
  glDisable(GL_DEPTH_TEST);
  const float mark_w = static_cast<float>(std::max(2.0, 3.0 * p.px_scale));
  glLineWidth(mark_w);
  for (const ContactMark& k : p.state.contacts) {
    const float a = std::clamp(k.strength, 0.0f, 1.0f);
    if (a <= 0.0f) continue;
    const Eigen::Vector3d& c = k.p_W;
    Colour(p.pal.contact, 0.2f * a);
    p.ids.next_blended();
    p.d.flat(p.d.disk, c, kContactRingM);
    LinesKeepIds(true);
    Colour(p.pal.contact, a);
    glLineWidth(1.5f * mark_w);
    p.d.flat(p.d.circle, c, kContactRingM);
    glLineWidth(mark_w);
    const double q = 0.5 * kContactRingM;
    glBegin(GL_LINES);
    glVertex3d(c.x() - q, c.y() - q, c.z());
    glVertex3d(c.x() + q, c.y() + q, c.z());
    glVertex3d(c.x() - q, c.y() + q, c.z());
    glVertex3d(c.x() + q, c.y() - q, c.z());
    glEnd();
    LinesKeepIds(false);
  }
  // The cross: light on a dark outline, to read on red rotors as on the floor.
  LinesKeepIds(true);
  for (int pass = 0; pass < 2; ++pass) {
    glLineWidth(pass == 0 ? 2.0f * mark_w : mark_w);
    if (pass == 0)
      Colour(Rgb(0, 0, 0), 0.8f);
    else
      Colour(p.pal.text, 1.0f);
    glBegin(GL_LINES);
    for (size_t i = 0; i < p.nv; ++i) {
      const VehicleFrame& v = p.state.vehicles[i];
      if (!v.down && !v.crashed) continue;
      const double r = 0.8 * Reach(p.scene.vehicles[i]) / std::sqrt(2.0);
      const Eigen::Vector3d c = v.p_W + Eigen::Vector3d(0, 0, 0.05);
      glVertex3d(c.x() - r, c.y() - r, c.z());
      glVertex3d(c.x() + r, c.y() + r, c.z());
      glVertex3d(c.x() - r, c.y() + r, c.z());
      glVertex3d(c.x() + r, c.y() - r, c.z());
    }
    glEnd();
  }
  LinesKeepIds(false);
  glLineWidth(mark_w);
  glEnable(GL_DEPTH_TEST);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
}

// The sizes of the overlay: font, line height, padding, the margin kept
// inside the frame (so tiles composed side by side do not run into each
// other), and the camera's right in the world.
struct Overlay {
  int px, lh, pad, margin;
  Eigen::Vector3d right;
};

// A label with name and altitude beside each vehicle.
void DrawVehicleLabels(Image& img, const Pass& p, const Overlay& o) {
  const int lpx = std::max(10, o.px * 4 / 5), llh = TextHeight(lpx);
  for (size_t i = 0; i < p.nv; ++i) {
    const VehicleGeom& g = p.scene.vehicles[i];
    const VehicleFrame& v = p.state.vehicles[i];
    const auto c = ProjectToPixel(p.camera, v.p_W, img.width, img.height);
    const auto e = ProjectToPixel(p.camera, v.p_W + Reach(g) * o.right, img.width, img.height);
    if (!c || !e) continue;
    const std::string label = AltitudeLabel(g, v);
    const int tw = TextWidth(label, lpx);
    int x = static_cast<int>(std::lround(e->x())) + o.pad;
    if (x + tw > img.width - o.margin) x = static_cast<int>(std::lround(2.0 * c->x() - e->x())) - o.pad - tw;
    const int y = static_cast<int>(std::lround(c->y())) - llh / 2;
    FillRect(img, x - 2, y, tw + 4, llh, Rgb(0, 0, 0), 0.40f);
    DrawText(img, x, y, label, lpx, (v.down || v.crashed) ? p.pal.alert : Lighten(g.colour, 0.45f).eval());
  }
}

// A scale bar, bottom left, in top-down (orthographic) views.
void DrawScaleBar(Image& img, const Pass& p, const Overlay& o) {
  if (!p.camera.orthographic) return;
  const auto a = ProjectToPixel(p.camera, p.camera.target_W, img.width, img.height);
  const auto b = ProjectToPixel(p.camera, p.camera.target_W + o.right, img.width, img.height);
  if (!a || !b) return;
  const int px = o.px, lh = o.lh, pad = o.pad, margin = o.margin;
  const double ppm = (*b - *a).norm();
  const double len_m = ScaleBarM(ppm, img.width);
  const int len = static_cast<int>(std::lround(len_m * ppm)), th = std::max(2, px / 6);
  const std::string label = engine::Significant(len_m, 3) + " m";
  const int tw = TextWidth(label, px);
  const int x0 = margin + pad, ybar = img.height - margin - pad - th;
  const int top = ybar - 2 * th - lh;
  FillRect(img, margin, top - pad, std::max(len, tw) + 2 * pad, ybar + th + pad - (top - pad), Rgb(0, 0, 0), 0.45f);
  FillRect(img, x0, ybar, len, th, p.pal.text);
  FillRect(img, x0, ybar - 2 * th, th, 3 * th, p.pal.text);
  FillRect(img, x0 + len - th, ybar - 2 * th, th, 3 * th, p.pal.text);
  DrawText(img, x0 + (len - tw) / 2, top, label, px, p.pal.text);
}

// Title and time top-left, the camera and the event lines below; returns the
// block's width.
int DrawTitleBlock(Image& img, const Pass& p, const Overlay& o, const std::string& camera_label) {
  std::vector<std::string> left;
  left.push_back(p.scene.title + "   t = " + Fixed(p.state.t_s, 2) + " s");
  if (!camera_label.empty()) left.push_back("camera: " + camera_label);
  for (const std::string& l : p.state.overlay) left.push_back(l);
  // A line wider than the frame (a long event) is wrapped at its spaces,
  // the continuation indented, so that nothing is cut off at the edge.
  const int room = img.width - 2 * o.margin - 2 * o.pad;
  std::vector<std::string> fitted;
  for (const std::string& l : left) {
    if (TextWidth(l, o.px) <= room) {
      fitted.push_back(l);
      continue;
    }
    std::string line;
    size_t at = 0;
    while (at < l.size()) {
      const size_t sp = l.find(' ', at + 1);
      const std::string word = l.substr(at, sp == std::string::npos ? std::string::npos : sp - at);
      if (!line.empty() && line != "    " && TextWidth(line + word, o.px) > room) {
        fitted.push_back(line);
        line = "    ";
        at += word.size() && word[0] == ' ' ? 1 : 0;  // the space that broke the line
        continue;
      }
      line += word;
      at = sp == std::string::npos ? l.size() : sp;
    }
    if (!line.empty() && line != "    ") fitted.push_back(line);
  }
  left = std::move(fitted);
  int wmax = 0;
  for (const auto& l : left) wmax = std::max(wmax, TextWidth(l, o.px));
  const int left_w = wmax + 2 * o.pad;
  FillRect(img, o.margin, o.margin, left_w, static_cast<int>(left.size()) * o.lh + 2 * o.pad, Rgb(0, 0, 0), 0.45f);
  for (size_t k = 0; k < left.size(); ++k)
    DrawText(img, o.margin + o.pad, o.margin + o.pad + static_cast<int>(k) * o.lh, left[k], o.px, p.pal.text);
  return left_w;
}

// The legend (colour, name, failed rotors' λ, down or crashed) top-right,
// or bottom-right when the frame is too narrow for it beside the title
// block of width left_w.
void DrawLegend(Image& img, const Pass& p, const Overlay& o, int left_w) {
  const int px = o.px, lh = o.lh, pad = o.pad, margin = o.margin;
  std::vector<std::string> legend;
  for (size_t i = 0; i < p.nv; ++i) {
    std::string l = p.scene.vehicles[i].name;
    const VehicleFrame& v = p.state.vehicles[i];
    for (int k = 0; k < 4; ++k)
      if (v.lambda[k] < 1.0) l += "  R" + std::to_string(k + 1) + " λ " + Fixed(v.lambda[k], 2);
    if (v.crashed)
      l += "  crashed";
    else if (v.down)
      l += "  down";
    legend.push_back(l);
  }
  if (legend.empty()) return;
  int lw = 0;
  for (const auto& l : legend) lw = std::max(lw, TextWidth(l, px));
  const int sw = std::max(6, px * 2 / 3);  // swatch
  const int bw = lw + sw + 3 * pad, bh = static_cast<int>(legend.size()) * lh + 2 * pad;
  const int x0 = img.width - margin - bw;
  const int y0 = x0 >= margin + left_w + 2 * pad ? margin : img.height - margin - bh;
  FillRect(img, x0, y0, bw, bh, Rgb(0, 0, 0), 0.45f);
  for (size_t i = 0; i < legend.size(); ++i) {
    const int y = y0 + pad + static_cast<int>(i) * lh;
    FillRect(img, x0 + pad, y + (lh - sw) / 2, sw, sw, p.scene.vehicles[i].colour);
    DrawText(img, x0 + 2 * pad + sw, y, legend[i], px,
             (p.state.vehicles[i].down || p.state.vehicles[i].crashed) ? p.pal.alert : p.pal.text);
  }
}

// The text drawn over the filtered frame: vehicle labels, scale bar, title
// block and legend.
void DrawOverlay(Image& img, const Pass& p, const std::string& camera_label) {
  const int px = OverlayFontPx(img.height);
  const Overlay o{px, TextHeight(px), std::max(3, px / 3), std::max(6, px / 2),
                  (p.camera.target_W - p.camera.eye_W).cross(p.camera.up_W).normalized()};
  DrawVehicleLabels(img, p, o);
  DrawScaleBar(img, p, o);
  const int left_w = DrawTitleBlock(img, p, o, camera_label);
  DrawLegend(img, p, o, left_w);
}

}  // namespace

// Clears the frame, sets the state every pass starts from, and loads the
// camera's projection and view.
void Renderer::Impl::begin_frame(const Palette& pal, const Camera& camera) const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glViewport(0, 0, w, h);
  glClearColor(pal.background[0], pal.background[1], pal.background[2], 0.0f);  // id 0
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  if (samples > 0) glEnable(GL_MULTISAMPLE);
  // Multisampling smooths lines too; GL_LINE_SMOOTH costs llvmpipe a slow path.
  if (samples > 0)
    glDisable(GL_LINE_SMOOTH);
  else
    glEnable(GL_LINE_SMOOTH);
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_CONSTANT_ALPHA, GL_ZERO);

  glMatrixMode(GL_PROJECTION);
  const Eigen::Matrix4d P = camera.projection(static_cast<double>(w) / h);
  glLoadMatrixd(P.data());
  glMatrixMode(GL_MODELVIEW);
  const Eigen::Matrix4d V = camera.view();
  glLoadMatrixd(V.data());
}

// Resolves the multisampled frame into OSMesa's buffer and reads it top-down
// into `image`, through the edge filter under AntiAliasing::kFxaa.
void Renderer::Impl::read_back(AntiAliasing aa) {
  if (fbo) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  glFinish();
  const size_t row = static_cast<size_t>(w) * 4;
  if (aa == AntiAliasing::kFxaa) {
    // The edge filter on the 3-D scene, reading OSMesa's bottom-up buffer
    // top down; the overlay text is drawn afterwards and stays crisp.
    FxaaFilter(&buffer[static_cast<size_t>(h - 1) * row], -static_cast<std::ptrdiff_t>(row), image.rgba.data(),
               static_cast<std::ptrdiff_t>(row), w, h, filter_threads, /*alpha_ids=*/true);
  } else {
    for (int y = 0; y < h; ++y)
      std::memcpy(&image.rgba[static_cast<size_t>(y) * row], &buffer[static_cast<size_t>(h - 1 - y) * row], row);
    for (size_t k = 3; k < image.rgba.size(); k += 4) image.rgba[k] = 255;
  }
}

// A frame, pass by pass: the opaque scene, the drop shadows, the translucent
// things, the marks over everything, then the image read back (and
// filtered) and the overlay text drawn on it.
const Image& Renderer::render(const Scene& scene, const FrameState& state, const Camera& camera,
                              const std::string& camera_label) {
  Impl& m = *impl_;
  m.make_current();
  const Draw d{m.list_cylinder, m.list_cube, m.list_circle, m.list_disk};
  SurfaceIds ids;
  Pass p{scene,
         state,
         camera,
         opts_.palette,
         d,
         ids,
         m.h / 720.0,
         std::min(scene.vehicles.size(), state.vehicles.size()),
         0.5 * scene.room_m.x(),
         0.5 * scene.room_m.y()};

  m.begin_frame(p.pal, camera);
  SetUpLights();
  DrawFloor(p);
  DrawGrid(p);
  DrawWalls(p);
  DrawObstacles(p);
  DrawVehicleBodies(p);
  DrawShadows(p);
  DrawTrailsAndCommands(p);
  DrawRotorDisks(p);
  DrawMarks(p);
  m.read_back(opts_.aa);
  if (opts_.overlay) DrawOverlay(m.image, p, camera_label);
  return m.image;
}

Image ComposeGrid(const std::vector<const Image*>& tiles, int cols, int border) {
  if (tiles.empty() || cols <= 0) return Image();
  const int tw = tiles[0]->width, th = tiles[0]->height;
  const int rows = (static_cast<int>(tiles.size()) + cols - 1) / cols;
  Image out(tw * cols, th * rows);
  for (size_t i = 0; i < tiles.size(); ++i) {
    const int ox = static_cast<int>(i) % cols * tw, oy = static_cast<int>(i) / cols * th;
    for (int y = 0; y < th && y < tiles[i]->height; ++y)
      std::memcpy(out.pixel(ox, oy + y), tiles[i]->pixel(0, y), static_cast<size_t>(std::min(tw, tiles[i]->width)) * 4);
  }
  for (size_t k = 3; k < out.rgba.size(); k += 4) out.rgba[k] = 255;
  if (border > 0) {
    const Rgb line(0.78f, 0.80f, 0.84f);
    for (int c = 1; c < cols; ++c) FillRect(out, c * tw - border / 2, 0, border, out.height, line);
    for (int r = 1; r < rows; ++r) FillRect(out, 0, r * th - border / 2, out.width, border, line);
  }
  return out;
}

void MarkHeld(Image& tile, const std::string& text) {
  FillRect(tile, 0, 0, tile.width, tile.height, Rgb(0, 0, 0), 0.40f);
  const int px = OverlayFontPx(tile.height) * 3 / 2;
  const int tw = TextWidth(text, px), th = TextHeight(px), pad = px / 2;
  const int x = (tile.width - tw) / 2, y = (tile.height - th) / 2;
  FillRect(tile, x - pad, y - pad, tw + 2 * pad, th + 2 * pad, Rgb(0, 0, 0), 0.65f);
  DrawText(tile, x, y, text, px, Palette{}.text);
}

}  // namespace raven::render
