#include "render/video.h"
#include "render/process.h"

#include <unistd.h>

#include <csignal>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace raven::render {

std::string FindExecutable(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0 ? name : "";
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) continue;
    const std::string p = dir + "/" + name;
    if (access(p.c_str(), X_OK) == 0 && !std::filesystem::is_directory(p)) return p;
  }
  return "";
}

std::string ValidateVideoSize(int width, int height) {
  if (width <= 0 || height <= 0) return "frame size must be positive";
  if (width > 8192 || height > 8192) return "frame size must be at most 8192x8192";
  if (width % 2 || height % 2)
    return "frame size " + std::to_string(width) + "x" + std::to_string(height) +
           " must be even in both directions (H.264 yuv420p)";
  return "";
}


VideoEncoder::VideoEncoder(const std::string& path, const VideoOptions& opts) : path_(path), opts_(opts) {
  const std::string bad = ValidateVideoSize(opts.width, opts.height);
  if (!bad.empty()) throw std::runtime_error(bad);
  const std::string ffmpeg = FindExecutable("ffmpeg");
  if (ffmpeg.empty()) throw std::runtime_error("ffmpeg not found on PATH (install the ffmpeg package)");
  partial_ = path + ".partial";
  log_ = path + ".ffmpeg.log";
  // ffmpeg opens the video as it finds it: an entry already
  // there (a link planted at a temporary name included) is removed first, never written through.
  std::error_code ec;
  std::filesystem::remove(partial_, ec);
  std::filesystem::remove(log_, ec);
  char fps[32];
  std::snprintf(fps, sizeof fps, "%.6g", opts.fps);
  // An argument vector, no shell (render/process.h): the file names are data.
  const std::vector<std::string> argv = {ffmpeg, "-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo",
                                         "-pix_fmt", "rgba", "-s",
                                         std::to_string(opts.width) + "x" + std::to_string(opts.height), "-r", fps,
                                         "-i", "-", "-c:v", "libx264", "-preset", opts.preset, "-crf",
                                         std::to_string(opts.crf), "-pix_fmt", "yuv420p", "-movflags", "+faststart",
                                         "-f", "mp4", partial_};
  std::signal(SIGPIPE, SIG_IGN);  // a dead ffmpeg is an error from fwrite, not a silent exit
  child_ = StartProcess(argv, log_, true);
  pipe_ = child_.in;
  if (!pipe_) {
    WaitProcess(child_);
    throw std::runtime_error("cannot start ffmpeg");
  }
}

VideoEncoder::~VideoEncoder() {
  if (pipe_) {
    WaitProcess(child_);
    std::error_code ec;
    std::filesystem::remove(partial_, ec);
  }
}

void VideoEncoder::write(const Image& frame) {
  if (!pipe_) throw std::runtime_error("video already finished");
  if (frame.width != opts_.width || frame.height != opts_.height)
    throw std::runtime_error("frame size does not match the video");
  if (std::fwrite(frame.rgba.data(), 1, frame.rgba.size(), pipe_) != frame.rgba.size())
    throw std::runtime_error("ffmpeg stopped accepting frames (see " + log_ + ")");
  ++frames_;
}

void VideoEncoder::finish() {
  if (!pipe_) return;
  const int rc = WaitProcess(child_);
  pipe_ = nullptr;
  std::error_code ec;
  if (rc != 0) {
    std::string msg;
    std::ifstream in(log_);
    std::getline(in, msg);
    std::filesystem::remove(partial_, ec);
    throw std::runtime_error("ffmpeg failed" + (msg.empty() ? std::string() : ": " + msg));
  }
  std::filesystem::remove(log_, ec);
  std::filesystem::rename(partial_, path_, ec);
  if (ec) throw std::runtime_error("cannot rename " + partial_ + " to " + path_ + ": " + ec.message());
}

}  // namespace raven::render
