// Pixels of known scenes: what must appear where, from the same matrices the
// renderer uses (render::ProjectToPixel).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <set>
#include <thread>

#include "engine/format.h"
#include "render/antialias.h"
#include "render/camera.h"
#include "render/image.h"
#include "render/renderer.h"

namespace raven::render {
namespace {

constexpr int kW = 320, kH = 240;

Scene Room() {
  Scene s;
  s.title = "test";
  s.room_m = Eigen::Vector3d(8, 8, 4);
  return s;
}

Scene WithPillarAndVehicle() {
  Scene s = Room();
  ObstacleGeom p;
  p.position_m = Eigen::Vector3d(1.0, 1.0, 0.0);
  p.radius_m = 0.3;
  p.height_m = 3.0;
  s.obstacles.push_back(p);
  VehicleGeom v;
  v.name = "q1";
  v.colour = VehiclePalette(0);
  v.hubs_B = PlusHubs(v.arm_m);
  s.vehicles.push_back(v);
  return s;
}

FrameState VehicleAt(const Eigen::Vector3d& p, double lambda1) {
  FrameState f;
  f.t_s = 1.0;
  VehicleFrame v;
  v.p_W = p;
  v.lambda[0] = lambda1;
  v.command_W = p + Eigen::Vector3d(0, 0.8, 0);
  f.vehicles.push_back(v);
  return f;
}

RendererOptions Opts(bool overlay = false) {
  RendererOptions o;
  o.width = kW;
  o.height = kH;
  o.overlay = overlay;
  return o;
}

Eigen::Vector3f At(const Image& img, const Eigen::Vector2d& px) {
  const int x = static_cast<int>(std::floor(px.x())), y = static_cast<int>(std::floor(px.y()));
  EXPECT_TRUE(x >= 0 && x < img.width && y >= 0 && y < img.height) << "pixel " << x << "," << y << " off the image";
  const uint8_t* p = img.pixel(std::clamp(x, 0, img.width - 1), std::clamp(y, 0, img.height - 1));
  return Eigen::Vector3f(p[0], p[1], p[2]) / 255.0f;
}

// The pixel nearest to colour `c` among px and its eight neighbours (thin lines).
Eigen::Vector3f NearestColour(const Image& img, const Eigen::Vector2d& px, const Rgb& c) {
  Eigen::Vector3f best = At(img, px);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const Eigen::Vector3f q = At(img, px + Eigen::Vector2d(dx, dy));
      if ((q - c).norm() < (best - c).norm()) best = q;
    }
  return best;
}

// Colours agree in hue when their directions in RGB space agree (lighting scales them).
double ChromaDistance(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return (a.normalized() - b.normalized()).norm();
}

Eigen::Vector2d Px(const Camera& c, const Eigen::Vector3d& p) {
  const auto px = ProjectToPixel(c, p, kW, kH);
  EXPECT_TRUE(px.has_value());
  return px.value_or(Eigen::Vector2d::Zero());
}

TEST(Renderer, PillarAtItsProjectedCentreBackgroundElsewhere) {
  Renderer r(Opts());
  const Scene empty = Room();
  const Scene full = WithPillarAndVehicle();
  const FrameState none;
  const Camera cam = BirdseyeCamera(full, double(kW) / kH);
  const Image bg = r.render(empty, none, cam);
  const Image img = r.render(full, none, cam);
  const Palette pal;
  const Eigen::Vector2d top = Px(cam, Eigen::Vector3d(1.0, 1.0, 3.0));
  const Eigen::Vector3f c = At(img, top);
  EXPECT_LT(ChromaDistance(c, pal.pillar), 0.08) << c.transpose();
  EXPECT_GT((c - At(bg, top)).norm(), 0.2) << "pillar indistinguishable from the floor";
  // Far from the pillar the picture is exactly the empty room's.
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(-3, 3, 0), Eigen::Vector3d(3, -3, 0), Eigen::Vector3d(-1, -2, 0)}) {
    const Eigen::Vector2d px = Px(cam, p);
    EXPECT_EQ((At(img, px) - At(bg, px)).norm(), 0.0f) << "at " << p.transpose();
  }
  // The floor colour of the palette, lit, is what the background is.
  EXPECT_LT(ChromaDistance(At(bg, Px(cam, Eigen::Vector3d(-1.25, -2.25, 0))), pal.floor), 0.08);
  // Outside the room: the clear colour exactly.
  const uint8_t* corner = bg.pixel(0, kH - 1);
  EXPECT_NEAR(corner[0] / 255.0, pal.background[0], 1.0 / 255 + 1e-6);
  EXPECT_NEAR(corner[2] / 255.0, pal.background[2], 1.0 / 255 + 1e-6);
}

TEST(Renderer, PillarSeenInPerspective) {
  Renderer r(Opts());
  const Scene full = WithPillarAndVehicle();
  const Camera cam = PerspectiveCamera(full);
  const Image img = r.render(full, FrameState{}, cam);
  const Image bg = r.render(Room(), FrameState{}, cam);
  const Eigen::Vector2d mid = Px(cam, Eigen::Vector3d(1.0, 1.0, 1.5));
  EXPECT_GT((At(img, mid) - At(bg, mid)).norm(), 0.1);
  EXPECT_LT(ChromaDistance(At(img, mid), Palette{}.pillar), 0.15) << At(img, mid).transpose();
}

TEST(Renderer, VehicleColourWhereItIsAndFailedRotorRed) {
  Renderer r(Opts());
  const Scene s = WithPillarAndVehicle();
  const Eigen::Vector3d p(-2.0, -1.0, 1.0);
  const FrameState f = VehicleAt(p, 0.3);
  const Camera cam = BirdseyeCamera(s, double(kW) / kH);
  const Image img = r.render(s, f, cam);
  const Eigen::Vector3f body = At(img, Px(cam, p + Eigen::Vector3d(0.02, 0.02, 0.1)));
  EXPECT_LT(ChromaDistance(body, s.vehicles[0].colour), 0.12) << body.transpose();
  const auto& hubs = s.vehicles[0].hubs_B;
  // Rotor 1 (lambda 0.3) red; rotor 3 (healthy) not.
  const Eigen::Vector3f r1 = At(img, Px(cam, p + hubs[0] + Eigen::Vector3d(0.06, 0.0, 0.1)));
  const Eigen::Vector3f r3 = At(img, Px(cam, p + hubs[2] + Eigen::Vector3d(-0.06, 0.0, 0.1)));
  EXPECT_LT(ChromaDistance(r1, Palette{}.failed_rotor), 0.15) << r1.transpose();
  EXPECT_GT(ChromaDistance(r3, Palette{}.failed_rotor), 0.4) << r3.transpose();
  // Healthy everywhere: no red at rotor 1.
  const Image healthy = r.render(s, VehicleAt(p, 1.0), cam);
  const Eigen::Vector3f h1 = At(healthy, Px(cam, p + hubs[0] + Eigen::Vector3d(0.06, 0.0, 0.1)));
  EXPECT_GT(ChromaDistance(h1, Palette{}.failed_rotor), 0.4) << h1.transpose();
  // Where the vehicle is not, the floor is.
  const Image bg = r.render(s, FrameState{}, cam);
  const Eigen::Vector2d away = Px(cam, Eigen::Vector3d(2.5, -2.5, 0));
  EXPECT_EQ((At(img, away) - At(bg, away)).norm(), 0.0f);
}

TEST(Renderer, FollowCameraCentresItsVehicle) {
  Renderer r(Opts());
  const Scene s = WithPillarAndVehicle();
  const Eigen::Vector3d p(-2.0, -1.0, 1.0);
  const FrameState f = VehicleAt(p, 1.0);
  const Camera cam = CameraByName(s, f, "follow:q1", double(kW) / kH);
  const Image img = r.render(s, f, cam);
  const Eigen::Vector2d c = Px(cam, p);
  EXPECT_NEAR(c.x(), kW / 2.0, 1.0);
  EXPECT_NEAR(c.y(), kH / 2.0, 1.0);
  EXPECT_LT(ChromaDistance(At(img, c), s.vehicles[0].colour), 0.15) << At(img, c).transpose();
  EXPECT_EQ(ValidateCameraName(s, "follow:q1"), "");
  EXPECT_NE(ValidateCameraName(s, "follow:nobody"), "");
  EXPECT_NE(ValidateCameraName(s, "sideways"), "");
}

TEST(Renderer, NeverBlank) {
  Renderer r(Opts());
  for (const std::string cam_name : {"birdseye", "perspective"}) {
    const Scene s = Room();
    const Image img = r.render(s, FrameState{}, CameraByName(s, FrameState{}, cam_name, double(kW) / kH));
    std::set<uint32_t> colours;
    for (int y = 0; y < kH; y += 3)
      for (int x = 0; x < kW; x += 3) {
        const uint8_t* p = img.pixel(x, y);
        colours.insert(p[0] << 16 | p[1] << 8 | p[2]);
      }
    EXPECT_GT(colours.size(), 3u) << cam_name;
  }
}

TEST(Renderer, SameStateSameImage) {
  const Scene s = WithPillarAndVehicle();
  const FrameState f = VehicleAt(Eigen::Vector3d(-2.0, -1.0, 1.0), 0.5);
  Renderer a(Opts(true)), b(Opts(true));
  const Camera cam = PerspectiveCamera(s);
  const Image first = a.render(s, f, cam, "perspective");
  const Image other = a.render(s, VehicleAt(Eigen::Vector3d(0.0, -2.0, 1.5), 1.0), cam, "perspective");
  const Image again = a.render(s, f, cam, "perspective");
  const Image fresh = b.render(s, f, cam, "perspective");
  EXPECT_TRUE(first.rgba == again.rgba);
  EXPECT_TRUE(first.rgba == fresh.rgba);
  EXPECT_FALSE(first.rgba == other.rgba);
}

TEST(Renderer, OverlayDrawsText) {
  const Scene s = WithPillarAndVehicle();
  const FrameState f = VehicleAt(Eigen::Vector3d(-2.0, -1.0, 1.0), 0.5);
  const Camera cam = BirdseyeCamera(s, double(kW) / kH);
  Renderer plain(Opts(false)), text(Opts(true));
  const Image a = plain.render(s, f, cam);
  const Image b = text.render(s, f, cam, "birdseye");
  int bright = 0;
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 60; ++x) bright += b.pixel(x, y)[0] > 220 && a.pixel(x, y)[0] < 200;
  EXPECT_GT(bright, 20);
}

// Text on a uniform image: which pixels it changed, and how many levels of
// grey it left there.
struct Ink {
  int changed = 0, full = 0, partial = 0;
  int x0 = 1 << 30, x1 = -1, y0 = 1 << 30, y1 = -1;  // bounding box of the changed pixels
};
Ink InkOf(const Image& img, uint8_t background) {
  Ink k;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t v = img.pixel(x, y)[1];
      if (v == background) continue;
      ++k.changed;
      (v == 255 ? k.full : k.partial) += 1;
      k.x0 = std::min(k.x0, x), k.x1 = std::max(k.x1, x), k.y0 = std::min(k.y0, y), k.y1 = std::max(k.y1, y);
    }
  return k;
}

Image Uniform(int w, int h, uint8_t v) {
  Image img(w, h);
  for (size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = (i % 4 == 3) ? 255 : v;
  return img;
}

// Text comes from FreeType (DejaVu Sans), anti-aliased, in mixed
// case: a lower-case glyph is not its capital, and units read "m/s".
TEST(Text, AntiAliasedMixedCaseWithinItsBox) {
  const int px = 18;
  Image lower = Uniform(200, 40, 128), upper = Uniform(200, 40, 128);
  const int wl = DrawText(lower, 10, 5, "6.80 m/s", px, Rgb(1, 1, 1), false);
  const int wu = DrawText(upper, 10, 5, "6.80 M/S", px, Rgb(1, 1, 1), false);
  EXPECT_FALSE(lower.rgba == upper.rgba);
  EXPECT_GT(wu, 0);
  EXPECT_NE(TextWidth("s", px), TextWidth("S", px));  // proportional: s is narrower than S
  EXPECT_EQ(wl, TextWidth("6.80 m/s", px));
  const Ink k = InkOf(lower, 128);
  EXPECT_GT(k.full, 0);
  // Anti-aliased: edges in between the text and the background, many levels of them.
  EXPECT_GT(k.partial, k.full / 4) << k.partial << " partial, " << k.full << " full";
  std::set<uint8_t> levels;
  for (size_t i = 1; i < lower.rgba.size(); i += 4) levels.insert(lower.rgba[i]);
  EXPECT_GT(levels.size(), 16u);
  // Inside the box the layout reserves: [x, x + width) by one line height.
  EXPECT_GE(k.x0, 10);
  EXPECT_LT(k.x1, 10 + wl);
  EXPECT_GE(k.y0, 5);
  EXPECT_LT(k.y1, 5 + TextHeight(px));
  // Lower case is lower: the x-height of "s" is below the cap height of "S".
  Image s1 = Uniform(40, 40, 0), s2 = Uniform(40, 40, 0);
  DrawText(s1, 5, 5, "s", px, Rgb(1, 1, 1), false);
  DrawText(s2, 5, 5, "S", px, Rgb(1, 1, 1), false);
  EXPECT_GT(InkOf(s1, 0).y0, InkOf(s2, 0).y0);
  EXPECT_FALSE(s1.rgba == s2.rgba);
  // Larger sizes draw larger text.
  EXPECT_GT(TextWidth("6.80 m/s", 2 * px), wl);
  EXPECT_GT(TextHeight(2 * px), TextHeight(px));
}

TEST(Text, UnicodeGlyphsAreDrawn) {
  Image img = Uniform(60, 40, 0);
  DrawText(img, 5, 5, "\u03bb", 20, Rgb(1, 1, 1), false);  // lambda, as the legend writes it
  EXPECT_GT(InkOf(img, 0).changed, 10);
}

// A font that is not there is one clear error naming the path.
TEST(Text, MissingFontIsAClearErrorNamingThePath) {
  ASSERT_EQ(CheckFont(), "");
  EXPECT_NE(FontFile().find(".ttf"), std::string::npos) << FontFile();
  const std::string bogus = "/nonexistent/raven/NoSuchFont.ttf";
  ::setenv("RAVEN_FONT", bogus.c_str(), 1);
  std::string error, check;
  try {
    FontFile();
  } catch (const std::exception& e) {
    error = e.what();
  }
  // A thread that has not drawn text yet loads the font afresh.
  std::thread([&check] { check = CheckFont(); }).join();
  ::unsetenv("RAVEN_FONT");
  EXPECT_NE(error.find(bogus), std::string::npos) << error;
  EXPECT_NE(check.find(bogus), std::string::npos) << check;
  EXPECT_EQ(check.find('\n'), std::string::npos) << check;
}

// The overlay's text is anti-aliased and mixed case.
TEST(Renderer, OverlayTextIsAntiAliasedAndMixedCase) {
  Scene s = Room();
  s.room_m = Eigen::Vector3d(1, 1, 1);  // a small room: the overlay lies on the plain background
  s.walls = false;
  const Camera cam = BirdseyeCamera(s, double(kW) / kH);
  Renderer r(Opts(true));
  FrameState lower, upper;
  lower.overlay = {"6.80 m/s"};
  upper.overlay = {"6.80 M/S"};
  const Image a = r.render(s, lower, cam);
  const Image b = r.render(s, upper, cam);
  EXPECT_FALSE(a.rgba == b.rgba);
  Renderer plain(Opts(false));
  const Image bg = plain.render(s, lower, cam);
  // In the overlay's band (the title line and the extra line), the changed
  // pixels take many levels of grey: anti-aliased edges, box and text.
  const int band = 3 * TextHeight(OverlayFontPx(kH));
  std::set<int> levels;
  int changed = 0;
  for (int y = 0; y < band; ++y)
    for (int x = 0; x < kW / 2; ++x)
      if (a.pixel(x, y)[1] != bg.pixel(x, y)[1]) ++changed, levels.insert(a.pixel(x, y)[1]);
  EXPECT_GT(changed, 100);
  EXPECT_GT(levels.size(), 16u);
}

// The top-down view tells a vehicle on the floor from one in the
// air: its drop shadow falls away from it along the light by its altitude,
// its label gives the altitude, and a vehicle that is down is crossed out.
TEST(Renderer, AGroundedVehicleLooksUnlikeAnAirborneOne) {
  const Scene s = WithPillarAndVehicle();
  const VehicleGeom& g = s.vehicles[0];
  const Camera cam = BirdseyeCamera(s, double(kW) / kH);
  Renderer r(Opts(false));
  const Image empty = r.render(s, FrameState{}, cam);
  const double bottom = 0.5 * g.body_height_m;
  for (const double alt : {1.0, 2.0}) {
    const Eigen::Vector3d p(-2.0, -2.0, alt + bottom);
    FrameState f = VehicleAt(p, 1.0);
    f.vehicles[0].show_command = false;
    const Image img = r.render(s, f, cam);
    EXPECT_NEAR(AltitudeM(g, f.vehicles[0]), alt, 1e-12);
    // The shadow of the body's centre lies beside the vehicle, the further the higher.
    const Eigen::Vector3d sh = ShadowOnFloor(p);
    EXPECT_GT((sh - p).head<2>().norm(), 0.4 * alt);
    const Eigen::Vector2d px = Px(cam, Eigen::Vector3d(sh.x(), sh.y(), 0.0));
    const Eigen::Vector3f in_shadow = At(img, px), floor = At(empty, px);
    EXPECT_LT(in_shadow.norm(), 0.8f * floor.norm()) << "altitude " << alt;
    EXPECT_LT(ChromaDistance(in_shadow, floor), 0.1) << "a shadow darkens the floor, it does not colour it";
  }
  // On the floor: the shadow is right under it, so no floor beside it darkens,
  // and the vehicle is crossed out (an X over it in the alert colour).
  const Eigen::Vector3d air(-2.0, -2.0, 1.0 + bottom), ground(-2.0, -2.0, bottom);
  FrameState f = VehicleAt(ground, 1.0);
  f.vehicles[0].show_command = false;
  f.vehicles[0].down = true;
  const Image down = r.render(s, f, cam);
  const Eigen::Vector3d sh = ShadowOnFloor(air);
  const Eigen::Vector2d px = Px(cam, Eigen::Vector3d(sh.x(), sh.y(), 0.0));
  EXPECT_EQ((At(down, px) - At(empty, px)).norm(), 0.0f);
  EXPECT_NEAR(AltitudeM(g, f.vehicles[0]), 0.0, 1e-12);
  // Along the X's diagonal, past the body, is the cross's light colour.
  const double reach = g.hubs_B[0].norm() + g.rotor_radius_m;
  const Eigen::Vector3d on_x = ground + Eigen::Vector3d(0.35 * reach, 0.35 * reach, 0.1);
  const Eigen::Vector3f x_colour = NearestColour(down, Px(cam, on_x), Palette{}.text);
  EXPECT_GT(x_colour.minCoeff(), 0.75f) << x_colour.transpose();
  FrameState flying = VehicleAt(air, 1.0);
  flying.vehicles[0].show_command = false;
  const Image up = r.render(s, flying, cam);
  const Eigen::Vector3d on_x_air = air + Eigen::Vector3d(0.35 * reach, 0.35 * reach, 0.1);
  const Eigen::Vector3f no_x = NearestColour(up, Px(cam, on_x_air), Palette{}.text);
  EXPECT_LT(no_x.minCoeff(), 0.6f) << no_x.transpose();
  // The labels say it: altitude, and down.
  EXPECT_EQ(AltitudeLabel(g, f.vehicles[0]).find(engine::Fixed(0.0, 1) + " m"), g.name.size() + 1);
  EXPECT_NE(AltitudeLabel(g, f.vehicles[0]).find("down"), std::string::npos);
  EXPECT_EQ(AltitudeLabel(g, flying.vehicles[0]).find("down"), std::string::npos);
  // ... beside the vehicle, in the picture: the labelled frames differ where the label is.
  Renderer labelled(Opts(true));
  const Image la = labelled.render(s, flying, cam), lg = labelled.render(s, f, cam);
  const Eigen::Vector2d right = Px(cam, ground + Eigen::Vector3d(reach, 0, 0));
  int differ = 0;
  for (int y = static_cast<int>(right.y()) - 6; y < static_cast<int>(right.y()) + 6; ++y)
    for (int x = static_cast<int>(right.x()); x < std::min(kW, static_cast<int>(right.x()) + 60); ++x)
      differ += la.pixel(x, y)[0] != lg.pixel(x, y)[0];
  EXPECT_GT(differ, 20);
}

// A collision is marked where it happened: a red ring and cross, fading.
TEST(Renderer, ContactMarkIsDrawnWhereItHappened) {
  const Scene s = Room();
  const Camera cam = BirdseyeCamera(s, double(kW) / kH);
  Renderer r(Opts(false));
  const Image empty = r.render(s, FrameState{}, cam);
  FrameState f;
  ContactMark m;
  m.p_W = Eigen::Vector3d(1.5, -1.0, 1.0);
  f.contacts.push_back(m);
  const Image marked = r.render(s, f, cam);
  // On the ring and at the cross's centre: red.
  for (const Eigen::Vector3d& q : {Eigen::Vector3d(m.p_W + Eigen::Vector3d(kContactRingM, 0, 0)), m.p_W}) {
    const Eigen::Vector3f c = NearestColour(marked, Px(cam, q), Palette{}.contact);
    EXPECT_LT(ChromaDistance(c, Palette{}.contact), 0.15) << c.transpose();
  }
  // Far from it, nothing changed; faded out, nothing at all.
  const Eigen::Vector2d away = Px(cam, Eigen::Vector3d(-2, 2, 0));
  EXPECT_EQ((At(marked, away) - At(empty, away)).norm(), 0.0f);
  f.contacts[0].strength = 0.0f;
  EXPECT_TRUE(r.render(s, f, cam).rgba == empty.rgba);
  // Half faded: between the two.
  f.contacts[0].strength = 0.5f;
  const Eigen::Vector2d ring = Px(cam, m.p_W + Eigen::Vector3d(kContactRingM, 0, 0));
  const Eigen::Vector3f half = At(r.render(s, f, cam), ring);
  EXPECT_LT((half - At(empty, ring)).norm(), (At(marked, ring) - At(empty, ring)).norm());
  EXPECT_GT((half - At(empty, ring)).norm(), 0.05f);
}

// The longest horizontal run of pixels of exactly this colour in rows [y0, y1).
int LongestRun(const Image& img, const Rgb& colour, int y0, int y1) {
  uint8_t c[3];
  for (int k = 0; k < 3; ++k) c[k] = static_cast<uint8_t>(colour[k] * 255.0f + 0.5f);
  int best = 0;
  for (int y = std::max(0, y0); y < std::min(img.height, y1); ++y) {
    int run = 0;
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.pixel(x, y);
      run = (p[0] == c[0] && p[1] == c[1] && p[2] == c[2]) ? run + 1 : 0;
      best = std::max(best, run);
    }
  }
  return best;
}

// The top-down view has a scale bar as long as its label says, at the
// camera's own scale; the perspective view has none.
TEST(Renderer, ScaleBarInTheTopDownView) {
  const Scene s = WithPillarAndVehicle();
  Renderer r(Opts(true));
  const Camera top = BirdseyeCamera(s, double(kW) / kH);
  const double ppm = (Px(top, Eigen::Vector3d(1, 0, 0)) - Px(top, Eigen::Vector3d(0, 0, 0))).norm();
  const double len_m = ScaleBarM(ppm, kW);
  EXPECT_GE(len_m * ppm, 24.0);
  EXPECT_LE(len_m * ppm, kW / 4.0);
  const Image img = r.render(s, FrameState{}, top, "birdseye");
  const int bottom = kH / 5;
  EXPECT_NEAR(LongestRun(img, Palette{}.text, kH - bottom, kH), len_m * ppm, 1.0);
  const Image persp = r.render(s, FrameState{}, PerspectiveCamera(s), "perspective");
  EXPECT_LT(LongestRun(persp, Palette{}.text, kH - bottom, kH), 0.5 * len_m * ppm);
  // Scales in 1-2-5 steps, 1 m where that fits.
  EXPECT_EQ(ScaleBarM(100.0, 1280), 1.0);
  EXPECT_LT(ScaleBarM(1000.0, 1280), 1.0);
  EXPECT_GT(ScaleBarM(10.0, 1280), 1.0);
}

// Tiles side by side: a border between them, and no overlay text reaching
// a tile's edge, so one tile's legend never runs into the next one's title.
TEST(Renderer, ComposedTilesKeepTheirTextApart) {
  const Scene s = WithPillarAndVehicle();
  FrameState f = VehicleAt(Eigen::Vector3d(-2.0, -1.0, 1.0), 0.5);
  f.overlay = {"run: baseline/adaptive", "16.42 s  q1  collision: other-pillar (pillar)"};
  const Camera cam = BirdseyeCamera(s, double(kW) / kH);
  Renderer text(Opts(true)), plain(Opts(false));
  const Image a = text.render(s, f, cam, "birdseye");
  const Image bare = plain.render(s, f, cam);
  for (int y = 0; y < kH; ++y) {  // the outermost columns and rows are the scene's
    ASSERT_EQ(std::memcmp(a.pixel(0, y), bare.pixel(0, y), 4), 0) << "left edge, row " << y;
    ASSERT_EQ(std::memcmp(a.pixel(kW - 1, y), bare.pixel(kW - 1, y), 4), 0) << "right edge, row " << y;
  }
  for (int x = 0; x < kW; ++x) ASSERT_EQ(std::memcmp(a.pixel(x, 0), bare.pixel(x, 0), 4), 0) << "top edge";
  const Image grid = ComposeGrid({&a, &a}, 2, 2);
  ASSERT_EQ(grid.width, 2 * kW);
  const uint8_t* seam = grid.pixel(kW, kH / 2);
  for (int y = 0; y < kH; ++y) {
    EXPECT_EQ(std::memcmp(grid.pixel(kW - 1, y), seam, 3), 0) << y;
    EXPECT_EQ(std::memcmp(grid.pixel(kW, y), seam, 3), 0) << y;
  }
  EXPECT_NE(std::memcmp(grid.pixel(kW - 2, 0), seam, 3), 0);  // the tile itself beside it
  // Without a border the grid is the tiles exactly.
  const Image plain_grid = ComposeGrid({&a, &bare}, 2);
  EXPECT_EQ(std::memcmp(plain_grid.pixel(kW - 1, 5), a.pixel(kW - 1, 5), 4), 0);
  EXPECT_EQ(std::memcmp(plain_grid.pixel(kW, 5), bare.pixel(0, 5), 4), 0);
}

// An overlay line wider than the frame (a long event) is wrapped, not cut
// off: the right edge stays the scene's, and the text takes more rows.
TEST(Renderer, AnOverlayLineWiderThanTheFrameIsWrapped) {
  const Scene s = WithPillarAndVehicle();
  FrameState f = VehicleAt(Eigen::Vector3d(-2.0, -1.0, 1.0), 0.5);
  std::string long_event = "2.00 s  q1  ftc:";
  for (int k = 0; k < 40; ++k) long_event += " word" + std::to_string(k);
  ASSERT_GT(TextWidth(long_event, OverlayFontPx(kH)), 2 * kW);
  const Camera cam = BirdseyeCamera(s, double(kW) / kH);
  Renderer text(Opts(true)), plain(Opts(false));
  FrameState short_f = f;
  short_f.overlay = {"2.00 s  q1  ftc: word0"};
  f.overlay = {long_event};
  const Image a = text.render(s, f, cam, "birdseye"), b = text.render(s, short_f, cam, "birdseye");
  const Image bare = plain.render(s, f, cam);
  for (int y = 0; y < kH; ++y)
    ASSERT_EQ(std::memcmp(a.pixel(kW - 1, y), bare.pixel(kW - 1, y), 4), 0) << "right edge, row " << y;
  // The rows the overlay box covers, down the left margin's first text column.
  auto box_rows = [&](const Image& img) {
    int rows = 0;
    for (int y = 0; y < kH; ++y) rows += std::memcmp(img.pixel(kW / 8, y), bare.pixel(kW / 8, y), 4) != 0;
    return rows;
  };
  EXPECT_GT(box_rows(a), box_rows(b) + 2 * TextHeight(OverlayFontPx(kH)));
}

// A held tile (its run has ended) is dimmed and says so across its middle.
TEST(Renderer, HeldTileIsDimmedAndMarked) {
  const Scene s = WithPillarAndVehicle();
  Renderer r(Opts(true));
  const Image last = r.render(s, VehicleAt(Eigen::Vector3d(-2.0, -1.0, 1.0), 0.5), BirdseyeCamera(s, double(kW) / kH));
  Image held = last;
  MarkHeld(held, "ended at 29.40 s");
  int darker = 0, brighter = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const int d = held.pixel(x, y)[1] - last.pixel(x, y)[1];
      darker += d < 0;
      // Bright text only in the middle band.
      if (d > 0) {
        ++brighter;
        EXPECT_LT(std::abs(y - kH / 2), TextHeight(OverlayFontPx(kH) * 3 / 2)) << x << "," << y;
      }
    }
  EXPECT_GT(darker, kW * kH / 2);
  EXPECT_GT(brighter, 50);
}

TEST(Renderer, Multisampled) {
  RendererOptions o = Opts();
  o.aa = AntiAliasing::kMsaa;
  Renderer r(o);
  EXPECT_GT(r.samples(), 1) << r.gl_renderer();
  // The default is the edge filter, which needs no multisampled framebuffer.
  EXPECT_EQ(Renderer(Opts()).samples(), 0);
}

// The edge filter (AntiAliasing::kFxaa).

RendererOptions WithAa(AntiAliasing aa, int scale = 1) {
  RendererOptions o = Opts();
  o.aa = aa;
  o.width = scale * kW;
  o.height = scale * kH;
  return o;
}

// A scene of slanted outlines: the pillar and three tilted vehicles, one with a failed (red) rotor, seen in
// perspective.
struct EdgeScene {
  Scene scene = WithPillarAndVehicle();
  FrameState state;
  Camera camera = PerspectiveCamera(scene);
  EdgeScene() {
    scene.walls = false;
    for (int i = 1; i < 3; ++i) {
      VehicleGeom v = scene.vehicles[0];
      v.name = "q" + std::to_string(i + 1);
      v.colour = VehiclePalette(i);
      scene.vehicles.push_back(v);
    }
    const Eigen::Vector3d at[3] = {{-1.0, -0.5, 1.2}, {0.3, -1.2, 0.8}, {-0.2, 0.9, 1.5}};
    for (int i = 0; i < 3; ++i) {
      VehicleFrame v;
      v.p_W = at[i];
      v.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.4 + 0.5 * i, Eigen::Vector3d(1, 2, 0.5).normalized()));
      v.lambda[0] = i == 0 ? 0.5 : 1.0;
      v.show_command = false;
      state.vehicles.push_back(v);
    }
  }
};

TEST(Fxaa, BringsTheEdgesOfARenderedSceneCloserToASupersampledReference) {
  const EdgeScene e;
  // The reference: 3x the size with 4x multisampling, averaged down (36 samples a pixel).
  Renderer big(WithAa(AntiAliasing::kMsaa, 3));
  const Image ref = Downsample(big.render(e.scene, e.state, e.camera), 3);
  Renderer off(WithAa(AntiAliasing::kOff)), fxaa(WithAa(AntiAliasing::kFxaa));
  const Image a = off.render(e.scene, e.state, e.camera), b = fxaa.render(e.scene, e.state, e.camera);
  const EdgeError ea = EdgeErrorAgainst(ref, a), eb = EdgeErrorAgainst(ref, b);
  EXPECT_GT(ea.edge_pixels, 500);
  EXPECT_LT(eb.mean_abs, ea.mean_abs) << "off " << ea.mean_abs << ", fxaa " << eb.mean_abs;
  // It smooths: some pixels change, far fewer than there are.
  long long changed = 0;
  for (size_t k = 0; k < a.rgba.size(); k += 4) changed += std::memcmp(&a.rgba[k], &b.rgba[k], 3) != 0;
  EXPECT_GT(changed, 50);
  EXPECT_LT(changed, kW * kH / 10);
}

TEST(Fxaa, AnImageOfOneColourIsUnchanged) {
  Image img(64, 48);
  for (size_t k = 0; k < img.rgba.size(); k += 4) {
    img.rgba[k] = 200;
    img.rgba[k + 1] = 40;
    img.rgba[k + 2] = 90;
    img.rgba[k + 3] = 255;
  }
  EXPECT_TRUE(Fxaa(img).rgba == img.rgba);
  EXPECT_TRUE(Fxaa(img, 3).rgba == img.rgba);
  EXPECT_TRUE(Fxaa(img, 1, /*alpha_ids=*/true).rgba == img.rgba);
}

TEST(Fxaa, ASteppedEdgeIsSmoothedAndTheThreadsAgree) {
  // A dark-light edge rising one pixel every 8 columns: aliased steps.
  Image img(96, 64);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      uint8_t* p = img.pixel(x, y);
      const uint8_t v = y >= 24 + x / 8 ? 220 : 30;
      p[0] = p[1] = p[2] = v;
      p[3] = 255;
    }
  const Image one = Fxaa(img, 1);
  int between = 0;
  for (size_t k = 0; k < one.rgba.size(); k += 4) between += one.rgba[k] > 40 && one.rgba[k] < 210;
  EXPECT_GT(between, 40);  // values between the two sides along the edge
  EXPECT_TRUE(Fxaa(img, 4).rgba == one.rgba);
}

TEST(Fxaa, LinesAndTheOverlayTextAreLeftAsDrawn) {
  // An empty room seen from above: the floor and its grid lines (drawn
  // smooth) are one surface, so inside the floor nothing is filtered.
  Scene s = Room();
  s.walls = false;
  const Camera cam = BirdseyeCamera(s, double(kW) / kH);
  Renderer off(WithAa(AntiAliasing::kOff)), fxaa(WithAa(AntiAliasing::kFxaa));
  const Image a = off.render(s, FrameState{}, cam), b = fxaa.render(s, FrameState{}, cam);
  const auto lo = ProjectToPixel(cam, Eigen::Vector3d(-3.9, 3.9, 0), kW, kH);
  const auto hi = ProjectToPixel(cam, Eigen::Vector3d(3.9, -3.9, 0), kW, kH);
  ASSERT_TRUE(lo && hi);
  int grid = 0;
  for (int y = static_cast<int>(lo->y()) + 1; y < static_cast<int>(hi->y()); ++y)
    for (int x = static_cast<int>(lo->x()) + 1; x < static_cast<int>(hi->x()); ++x) {
      ASSERT_EQ(std::memcmp(a.pixel(x, y), b.pixel(x, y), 4), 0) << x << "," << y;
      grid += std::memcmp(a.pixel(x, y), a.pixel(static_cast<int>(lo->x()) + 3, static_cast<int>(lo->y()) + 3), 3) != 0;
    }
  EXPECT_GT(grid, 1000);  // the grid lines are there
  // The text is drawn after the filter: the title over the background is
  // the same pixels with and without it.
  RendererOptions ot = WithAa(AntiAliasing::kOff), ft = WithAa(AntiAliasing::kFxaa);
  ot.overlay = ft.overlay = true;
  Renderer off_text(ot), fxaa_text(ft);
  const Image c = off_text.render(s, FrameState{}, cam), d = fxaa_text.render(s, FrameState{}, cam);
  const int box_h = 2 * TextHeight(OverlayFontPx(kH));
  const auto floor_edge = ProjectToPixel(cam, Eigen::Vector3d(-4.0, 0, 0), kW, kH);
  ASSERT_TRUE(floor_edge);
  int lit = 0;
  for (int y = 0; y < box_h; ++y)
    for (int x = 0; x < static_cast<int>(floor_edge->x()) - 2; ++x) {
      ASSERT_EQ(std::memcmp(c.pixel(x, y), d.pixel(x, y), 4), 0) << x << "," << y;
      lit += c.pixel(x, y)[1] > 200;
    }
  EXPECT_GT(lit, 20);  // the title is in that band
}

TEST(AntiAliasingName, ParsesTheModesAndNamesThem) {
  AntiAliasing m = AntiAliasing::kOff;
  int n = 0;
  EXPECT_EQ(ParseAntiAliasing("fxaa", &m, &n), "");
  EXPECT_EQ(m, AntiAliasing::kFxaa);
  EXPECT_EQ(ParseAntiAliasing("msaa4", &m, &n), "");
  EXPECT_EQ(m, AntiAliasing::kMsaa);
  EXPECT_EQ(n, 4);
  EXPECT_EQ(AntiAliasingName(m, n), "msaa4");
  EXPECT_EQ(ParseAntiAliasing("off", &m, &n), "");
  EXPECT_EQ(m, AntiAliasing::kOff);
  for (const char* bad : {"", "FXAA", "msaa3", "msaa4x", "smaa"})
    EXPECT_NE(ParseAntiAliasing(bad, &m, &n).find("must be off, fxaa, msaa4"), std::string::npos) << bad;
}

}  // namespace
}  // namespace raven::render

// A PNG goes through the one output writer: a
// link planted at its temporary name is not written through, and the file
// read back is the image written.
TEST(Png, WrittenThroughTheAtomicWriterNotThroughALink) {
  namespace fs = std::filesystem;
  const fs::path d = fs::path(::testing::TempDir()) / "raven_png_link";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string png = (d / "frame.png").string(), victim = (d / "victim.txt").string();
  std::ofstream(victim) << "keep me";
  fs::create_symlink(victim, png + ".partial");
  raven::render::Image img(7, 5);
  for (size_t k = 0; k < img.rgba.size(); ++k) img.rgba[k] = static_cast<uint8_t>(k * 37);
  raven::render::WritePng(png, img);
  std::ifstream in(victim);
  std::string kept;
  std::getline(in, kept);
  EXPECT_EQ(kept, "keep me");
  EXPECT_FALSE(fs::exists(fs::symlink_status(png + ".partial")));
  const raven::render::Image back = raven::render::ReadPng(png);
  EXPECT_EQ(back.width, img.width);
  EXPECT_EQ(back.height, img.height);
  EXPECT_TRUE(back.rgba == img.rgba);
}
