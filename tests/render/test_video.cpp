// The frames the encoder hands ffmpeg (render/video.h): YUV 4:2:0 converted
// in Raven, so the colours of the video are ours to get right. Checked
// against BT.601's published values, between the SSE2 and scalar paths bit
// for bit, and through ffmpeg and back.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "render/image.h"
#include "render/video.h"

namespace raven::render {
namespace {

void Set(Image& img, int x, int y, uint8_t r, uint8_t g, uint8_t b) {
  uint8_t* p = img.pixel(x, y);
  p[0] = r;
  p[1] = g;
  p[2] = b;
  p[3] = 255;
}

Image Solid(int w, int h, uint8_t r, uint8_t g, uint8_t b) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) Set(img, x, y, r, g, b);
  return img;
}

std::array<int, 3> YuvOf(uint8_t r, uint8_t g, uint8_t b) {
  std::vector<uint8_t> out;
  RgbaToI420(Solid(8, 4, r, g, b), &out);
  return {out[0], out[32], out[32 + 8]};
}

// BT.601 studio range: the 8-bit Y, Cb, Cr of the 100% colour bars as the
// standard's tables give them (Rec. ITU-R BT.601), each within 1.
TEST(VideoFrames, SolidColoursHaveTheirBt601Values) {
  struct Case {
    uint8_t r, g, b;
    int y, u, v;
  };
  const Case cases[] = {{255, 255, 255, 235, 128, 128}, {0, 0, 0, 16, 128, 128},     {255, 0, 0, 81, 90, 240},
                        {0, 255, 0, 145, 54, 34},       {0, 0, 255, 41, 240, 110},   {255, 255, 0, 210, 16, 146},
                        {0, 255, 255, 170, 166, 16},    {255, 0, 255, 106, 202, 222}};
  for (const Case& c : cases) {
    const std::array<int, 3> got = YuvOf(c.r, c.g, c.b);
    const int want[3] = {c.y, c.u, c.v};
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(got[k], want[k], 1) << "rgb " << int(c.r) << "," << int(c.g) << "," << int(c.b) << " plane " << k;
  }
}

// A chroma sample is its 2 x 2 block's mean: a block half red, half blue
// gets the chroma of their average colour, and each pixel keeps its own luma.
TEST(VideoFrames, ChromaIsTheMeanOfEachTwoByTwoBlock) {
  Image img = Solid(4, 2, 255, 0, 0);
  Set(img, 1, 0, 0, 0, 255);
  Set(img, 1, 1, 0, 0, 255);  // block 0: left column red, right column blue
  std::vector<uint8_t> out;
  RgbaToI420(img, &out);
  const std::array<int, 3> red = YuvOf(255, 0, 0), blue = YuvOf(0, 0, 255), mean = YuvOf(128, 0, 128);
  EXPECT_EQ(out[0], red[0]);
  EXPECT_EQ(out[1], blue[0]);
  EXPECT_EQ(out[4], red[0]);
  EXPECT_EQ(out[5], blue[0]);
  EXPECT_NEAR(out[8], mean[1], 1);      // U of block 0
  EXPECT_NEAR(out[8 + 2], mean[2], 1);  // V of block 0
  EXPECT_EQ(out[9], red[1]);            // block 1 is all red
  EXPECT_EQ(out[8 + 3], red[2]);
}

TEST(VideoFrames, TheSse2PathIsTheScalarArithmeticBitForBit) {
  std::mt19937 rng(7);
  for (const auto& size : std::vector<std::pair<int, int>>{{2, 2}, {6, 4}, {10, 6}, {64, 32}, {1282, 10}}) {
    Image img(size.first, size.second);
    for (auto& byte : img.rgba) byte = static_cast<uint8_t>(rng());
    std::vector<uint8_t> fast, slow;
    RgbaToI420(img, &fast);
    RgbaToI420Scalar(img, &slow);
    ASSERT_EQ(fast.size(), slow.size());
    size_t differ = 0;
    for (size_t i = 0; i < fast.size(); ++i) differ += fast[i] != slow[i];
    EXPECT_EQ(differ, 0u) << size.first << "x" << size.second;
  }
}

TEST(VideoFrames, AnOddOrMismatchedFrameIsRefused) {
  std::vector<uint8_t> out;
  EXPECT_THROW(RgbaToI420(Solid(3, 2, 0, 0, 0), &out), std::invalid_argument);
  Image bad(4, 4);
  bad.rgba.resize(10);
  EXPECT_THROW(RgbaToI420(bad, &out), std::invalid_argument);
}

// Through ffmpeg and back: the decoded video shows the colours drawn (within
// H.264's loss on flat fields), so the range and matrix the video is tagged
// with are the ones its samples were made with.
TEST(VideoFrames, TheVideoDecodesToTheColoursDrawn) {
  if (FindExecutable("ffmpeg").empty()) GTEST_SKIP() << "ffmpeg not on PATH";
  const int w = 128, h = 64;
  Image img(w, h);
  const uint8_t pal[8][3] = {{255, 255, 255}, {20, 20, 20},   {200, 40, 40},  {40, 160, 60},
                             {50, 70, 220},   {230, 200, 60}, {90, 200, 210}, {128, 128, 128}};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const uint8_t* c = pal[(x / 32) + 4 * (y / 32)];
      Set(img, x, y, c[0], c[1], c[2]);
    }
  const std::string path =
      (std::filesystem::temp_directory_path() / ("raven_test_video_" + std::to_string(::getpid()) + ".mp4")).string();
  {
    VideoOptions o;
    o.width = w;
    o.height = h;
    VideoEncoder enc(path, o);
    for (int k = 0; k < 5; ++k) enc.write(img);
    enc.finish();
  }
  const std::string cmd = "ffmpeg -v error -i '" + path + "' -frames:v 1 -f rawvideo -pix_fmt rgb24 -";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::vector<uint8_t> rgb(static_cast<size_t>(w) * h * 3);
  const size_t got = std::fread(rgb.data(), 1, rgb.size(), p);
  pclose(p);
  std::filesystem::remove(path);
  ASSERT_EQ(got, rgb.size());
  // Each field's centre (away from the chroma edges between fields).
  for (int f = 0; f < 8; ++f) {
    const int cx = 32 * (f % 4) + 16, cy = 32 * (f / 4) + 16;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(rgb[(static_cast<size_t>(cy) * w + cx) * 3 + k], pal[f][k], 4) << "field " << f << " channel " << k;
  }
}

}  // namespace
}  // namespace raven::render
