// Pixels of known scenes: what must appear where, from the same matrices the
// renderer uses (render::ProjectToPixel).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "render/camera.h"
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
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 60; ++x) bright += b.pixel(x, y)[0] > 220 && a.pixel(x, y)[0] < 200;
  EXPECT_GT(bright, 20);
}

TEST(Renderer, Multisampled) {
  Renderer r(Opts());
  EXPECT_GT(r.samples(), 1) << r.gl_renderer();
}

}  // namespace
}  // namespace raven::render
