#include "worlds/view/serve.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/log.h"
#include "engine/process.h"
#include "worlds/view/view_folder.h"

namespace raven::worlds {

namespace fs = std::filesystem;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

std::string ContentType(const fs::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".json") return "application/json";
  if (e == ".png") return "image/png";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".csv" || e == ".md" || e == ".txt") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

void SendAll(int fd, const std::string& s) {
  size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::send(fd, s.data() + done, s.size() - done, MSG_NOSIGNAL);
    if (n <= 0) return;  // the browser went away
    done += static_cast<size_t>(n);
  }
}

void Respond(int fd, int status, const std::string& type, const std::string& body) {
  const char* reason = status == 200   ? "OK"
                       : status == 404 ? "Not Found"
                       : status == 400 ? "Bad Request"
                       : status == 405 ? "Method Not Allowed"
                                       : "Internal Server Error";
  std::ostringstream h;
  h << "HTTP/1.1 " << status << " " << reason << "\r\nContent-Type: " << type << "\r\nContent-Length: " << body.size()
    << "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n";
  SendAll(fd, h.str() + body);
}

std::string UrlDecode(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i] == '+' ? ' ' : s[i];
    }
  }
  return out;
}

// The file a URL path names under root, or "" when it leaves the root or
// names a hidden file.
fs::path Resolve(const fs::path& root, const std::string& url_path) {
  fs::path rel;
  std::stringstream ss(UrlDecode(url_path));
  for (std::string seg; std::getline(ss, seg, '/');) {
    if (seg.empty() || seg == ".") continue;
    if (seg[0] == '.' || seg.find('\0') != std::string::npos) return {};
    rel /= seg;
  }
  fs::path p = root / rel;
  if (fs::is_directory(p)) p /= "index.html";
  return p;
}

// /api/fly?index=N: the point's replay, flown first when it has not been.
void Fly(int fd, const ServeOptions& o, const std::string& query) {
  auto fail = [&](int status, const std::string& msg) {
    Respond(fd, status, "application/json", nlohmann::json({{"error", msg}}).dump());
  };
  if (o.sweep_dir.empty()) return fail(400, "this page is not a sweep's: there are no points to fly");
  std::string index;
  if (query.rfind("index=", 0) == 0) index = query.substr(6);
  if (index.empty() || index.find_first_not_of("0123456789") != std::string::npos || index.size() > 9)
    return fail(400, "index must be a whole number, got '" + index + "'");
  const fs::path point = fs::path(o.sweep_dir) / "points" / index;
  if (!fs::is_regular_file(point / "timeseries.csv")) {
    if (const std::string bad = engine::MakeOutputFolder(point.parent_path().string()); !bad.empty())
      return fail(500, bad);
    const std::string log = (point.parent_path() / (index + ".log")).string();
    std::fprintf(stderr, "raven view: flying point %s of %s\n", index.c_str(), o.sweep_dir.c_str());
    // An empty scenario: the copy the sweep keeps of the one it flew (sweep.json), not the file, which may have
    // changed.
    const int code = engine::RunProcess({o.raven_exe, "run", "", "--sweep-point", o.sweep_dir, index, "--quiet"}, log);
    // 1: flown, but its row differs from the sweep's (the log says how); still a replay.
    if ((code != 0 && code != 1) || !fs::is_regular_file(point / "timeseries.csv"))
      return fail(500, "raven run --sweep-point " + o.sweep_dir + " " + index + " failed (exit " +
                           std::to_string(code) + "; see " + log + ")");
  }
  ViewOptions vo;
  vo.in_dir = point.string();
  vo.out_dir = (point / "view").string();
  try {
    WriteViewFolder(vo);
    if (!o.sweep_page.empty()) {
      ViewOptions so;
      so.in_dir = o.sweep_dir;
      so.out_dir = o.sweep_page;
      WriteViewFolder(so);
    }
  } catch (const std::exception& e) {
    return fail(500, e.what());
  }
  const std::string url =
      "/" + fs::relative(fs::absolute(point / "view" / "index.html"), fs::absolute(o.root)).generic_string();
  Respond(fd, 200, "application/json", nlohmann::json({{"replay", url}}).dump());
}

void Handle(int fd, const ServeOptions& o) {
  std::string req;
  char buf[4096];
  while (req.find("\r\n\r\n") == std::string::npos && req.size() < 65536) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 5000) <= 0) return;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return;
    req.append(buf, static_cast<size_t>(n));
  }
  std::istringstream line(req.substr(0, req.find("\r\n")));
  std::string method, target;
  line >> method >> target;
  if (method != "GET" && method != "HEAD") return Respond(fd, 405, "text/plain", "GET only\n");
  const size_t q = target.find('?');
  const std::string path = target.substr(0, q), query = q == std::string::npos ? "" : target.substr(q + 1);
  if (path == "/api/fly") return Fly(fd, o, query);
  if (path == "/api/ping")
    return Respond(fd, 200, "application/json",
                   "{\"fly\":" + std::string(o.sweep_dir.empty() ? "false" : "true") + "}");
  const fs::path file = Resolve(o.root, path);
  std::ifstream in(file, std::ios::binary);
  if (file.empty() || !fs::is_regular_file(file) || !in) return Respond(fd, 404, "text/plain", "not found\n");
  std::ostringstream body;
  body << in.rdbuf();
  Respond(fd, 200, ContentType(file), method == "HEAD" ? "" : body.str());
}

}  // namespace

int Serve(const ServeOptions& o) {
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (s < 0) throw std::runtime_error(std::string("--serve: socket: ") + std::strerror(errno));
  const int one = 1;
  ::setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // 127.0.0.1 only
  addr.sin_port = htons(static_cast<uint16_t>(o.port));
  if (::bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(s, 16) != 0) {
    const std::string why = std::strerror(errno);
    ::close(s);
    throw std::runtime_error("--serve: cannot listen on 127.0.0.1:" + std::to_string(o.port) + ": " + why);
  }
  socklen_t len = sizeof addr;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&addr), &len);
  struct sigaction sa {};
  sa.sa_handler = OnSignal;  // no SA_RESTART: poll() returns on the signal
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
  if (o.on_listening) o.on_listening("http://127.0.0.1:" + std::to_string(ntohs(addr.sin_port)) + "/" + o.page);
  while (!g_stop) {
    pollfd p{s, POLLIN, 0};
    if (::poll(&p, 1, 250) <= 0) continue;
    const int c = ::accept4(s, nullptr, nullptr, SOCK_CLOEXEC);
    if (c < 0) continue;
    Handle(c, o);
    ::close(c);
  }
  ::close(s);
  return 0;
}

}  // namespace raven::worlds
