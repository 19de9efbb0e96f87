#include "calibration/review/review_server.h"

#include <arpa/inet.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include <httplib.h>

#include "datasets/error.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

std::string RandomToken() {
  std::random_device device;
  std::ostringstream out;
  for (int i = 0; i < 4; ++i) {
    const std::uint64_t word = (static_cast<std::uint64_t>(device()) << 32) ^ device();
    out << std::hex;
    out.width(8);
    out.fill('0');
    out << (word & 0xffffffffu);
  }
  return out.str();
}

// Equal strings, in time independent of where they differ.
bool SameSecret(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

bool IsIpLiteral(const std::string& host) {
  std::array<unsigned char, 16> buffer{};
  return ::inet_pton(AF_INET, host.c_str(), buffer.data()) == 1 ||
         ::inet_pton(AF_INET6, host.c_str(), buffer.data()) == 1;
}

bool IsAnyAddress(const std::string& address) { return address == "0.0.0.0" || address == "::"; }

bool IsLoopback(const std::string& address) {
  return address == "::1" || address.rfind("127.", 0) == 0 || address == "localhost";
}

std::string HostPort(const std::string& address, int port) {
  const bool v6 = address.find(':') != std::string::npos;
  return (v6 ? "[" + address + "]" : address) + ":" + std::to_string(port);
}

std::string CookieValue(const std::string& header, const std::string& name) {
  std::size_t at = 0;
  while (at < header.size()) {
    std::size_t end = header.find(';', at);
    if (end == std::string::npos) end = header.size();
    std::string item = header.substr(at, end - at);
    const std::size_t start = item.find_first_not_of(' ');
    item = start == std::string::npos ? "" : item.substr(start);
    if (item.rfind(name + "=", 0) == 0) return item.substr(name.size() + 1);
    at = end + 1;
  }
  return "";
}

std::string ContentType(const std::string& name) {
  const std::string ext = fs::path(name).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  return "application/octet-stream";
}

std::string ErrorJson(const std::string& message) {
  std::string escaped;
  for (const char c : message) {
    if (c == '"' || c == '\\') {
      escaped += '\\';
      escaped += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      escaped += ' ';
    } else {
      escaped += c;
    }
  }
  return "{\"error\":\"" + escaped + "\"}";
}

}  // namespace

void ReviewServerOptions::Check() const {
  if (port < 0 || port > 65535) throw Error("--port must be 0..65535 (0 = any free port)");
  if (bind_address.empty()) throw Error("--bind must name an address");
  if (max_body_bytes < 1024) throw Error("the request size limit must be >= 1024 bytes");
}

std::string FindReviewWebRoot() {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("BRUSHLAB_REVIEW_WEB"); env && *env) candidates.emplace_back(env);
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) candidates.push_back(exe.parent_path().parent_path() / "share" / "brushlab" / "review");
#ifdef BRUSHLAB_REVIEW_SOURCE_WEB
  candidates.emplace_back(BRUSHLAB_REVIEW_SOURCE_WEB);
#endif
  std::string looked;
  for (const fs::path& dir : candidates) {
    if (fs::is_regular_file(dir / "index.html", error)) return fs::canonical(dir, error).string();
    looked += (looked.empty() ? "" : ", ") + dir.string();
  }
  throw Error("cannot find the review page (index.html) in " + looked +
              "; set BRUSHLAB_REVIEW_WEB to its folder");
}

struct ReviewServer::Impl {
  ReviewSession& session;
  ReviewServerOptions options;
  httplib::Server server;
  int port = 0;
  std::string token;
  std::string web_root;
  // The files the page may ask for, by exact name.
  std::set<std::string> files;
  std::set<std::string> allowed_hosts;

  Impl(ReviewSession& s, const ReviewServerOptions& o) : session(s), options(o) {
    options.Check();
    token = options.token.empty() ? RandomToken() : options.token;
    web_root = options.web_root.empty() ? FindReviewWebRoot() : options.web_root;
    std::error_code error;
    for (const auto& entry : fs::directory_iterator(web_root, error)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_regular_file() && name.find_first_not_of(
              "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-") == std::string::npos &&
          name[0] != '.') {
        files.insert(name);
      }
    }
    if (error || !files.count("index.html")) throw Error(web_root + ": no index.html to serve");

    // SO_REUSEADDR alone: httplib's default SO_REUSEPORT would let a second
    // process listen on the same port and take half of the requests.
    server.set_socket_options([](socket_t sock) {
      int yes = 1;
      ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    });
    server.set_payload_max_length(options.max_body_bytes);
    server.set_read_timeout(10, 0);
    server.set_write_timeout(10, 0);
    server.set_keep_alive_max_count(100);
    // A browser keeps up to six idle connections per tab, each holding a
    // worker while it waits: enough workers for a few tabs, and idle
    // connections closed soon.
    server.set_keep_alive_timeout(2);
    server.new_task_queue = [] { return new httplib::ThreadPool(24); };
    Routes();

    if (options.port == 0) {
      port = server.bind_to_any_port(options.bind_address);
      if (port < 0) throw Error(options.bind_address + ": cannot listen (not an address of this machine?)");
    } else {
      if (!server.bind_to_port(options.bind_address, options.port)) {
        throw Error(HostPort(options.bind_address, options.port) +
                    ": cannot listen: the port is in use or the address is not this machine's "
                    "(try --port 0 for any free port)");
      }
      port = options.port;
    }
    allowed_hosts.insert(HostPort(options.bind_address, port));
    if (IsLoopback(options.bind_address)) {
      allowed_hosts.insert("localhost:" + std::to_string(port));
      allowed_hosts.insert(HostPort("127.0.0.1", port));
    }
  }

  std::string CookieName() const { return "brushlab_review_" + std::to_string(port); }

  bool HostAllowed(const std::string& host) const {
    if (allowed_hosts.count(host)) return true;
    if (!IsAnyAddress(options.bind_address)) return false;
    // Bound to every address: any numeric address with our port (a DNS
    // name is what a rebinding attack uses).
    const std::string suffix = ":" + std::to_string(port);
    if (host.size() <= suffix.size() || host.compare(host.size() - suffix.size(), suffix.size(), suffix) != 0) {
      return false;
    }
    std::string name = host.substr(0, host.size() - suffix.size());
    if (name.size() > 2 && name.front() == '[' && name.back() == ']') name = name.substr(1, name.size() - 2);
    return IsIpLiteral(name);
  }

  static void Fail(httplib::Response& res, int status, const std::string& message) {
    res.status = status;
    res.set_content(ErrorJson(message), "application/json");
  }

  void Routes() {
    server.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      res.set_header("X-Content-Type-Options", "nosniff");
      res.set_header("X-Frame-Options", "DENY");
      res.set_header("Referrer-Policy", "no-referrer");
      res.set_header("Cache-Control", "no-store");
      res.set_header("Content-Security-Policy",
                     "default-src 'self'; img-src 'self' blob: data:; style-src 'self'; "
                     "script-src 'self'; connect-src 'self'; frame-ancestors 'none'");
      if (!HostAllowed(req.get_header_value("Host"))) {
        Fail(res, 421, "this server answers only to " + *allowed_hosts.begin() +
                           " (Host header '" + req.get_header_value("Host") + "' refused)");
        return httplib::Server::HandlerResponse::Handled;
      }
      const bool query_ok = req.has_param("token") && SameSecret(req.get_param_value("token"), token);
      const bool cookie_ok = SameSecret(CookieValue(req.get_header_value("Cookie"), CookieName()), token);
      if (!query_ok && !cookie_ok) {
        Fail(res, 403, "missing or wrong token: open the address brushlab review printed");
        return httplib::Server::HandlerResponse::Handled;
      }
      if (query_ok) {
        res.set_header("Set-Cookie", CookieName() + "=" + token + "; Path=/; HttpOnly; SameSite=Strict");
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });

    const auto guarded = [this](const std::function<void(const httplib::Request&, httplib::Response&)>& f) {
      return [f](const httplib::Request& req, httplib::Response& res) {
        try {
          f(req, res);
        } catch (const ReviewConflict& e) {
          Fail(res, 409, e.what());
        } catch (const ReviewNotFound& e) {
          Fail(res, 404, e.what());
        } catch (const Error& e) {
          Fail(res, 400, e.what());
        } catch (const std::exception& e) {
          Fail(res, 500, std::string("internal error: ") + e.what());
        }
      };
    };
    const auto stroke_of = [](const httplib::Request& req) {
      try {
        return std::stoi(req.matches[1].str());
      } catch (const std::exception&) {
        throw ReviewNotFound("no stroke " + req.matches[1].str());
      }
    };

    server.Get("/api/session", guarded([this](const httplib::Request&, httplib::Response& res) {
                 res.set_content(session.SessionJson(), "application/json");
               }));
    server.Get(R"(/api/footprints/(\d{1,9}))",
               guarded([this, stroke_of](const httplib::Request& req, httplib::Response& res) {
                 res.set_content(session.FootprintJson(stroke_of(req)), "application/json");
               }));
    server.Post(R"(/api/footprints/(\d{1,9}))",
                guarded([this, stroke_of](const httplib::Request& req, httplib::Response& res) {
                  const int stroke = stroke_of(req);
                  try {
                    const auto started = std::chrono::steady_clock::now();
                    res.set_content(session.Edit(stroke, req.body), "application/json");
                    // How long the server took to check, save (journal) and
                    // answer the edit, for the page's timing figures.
                    const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - started;
                    res.set_header("Server-Timing", "save;dur=" + std::to_string(took.count()));
                  } catch (const ReviewConflict& e) {
                    // The page reloads the footprint from what it gets back.
                    res.status = 409;
                    const std::string error = ErrorJson(e.what());
                    res.set_content(error.substr(0, error.size() - 1) + ",\"footprint\":" +
                                        session.FootprintJson(stroke) + "}",
                                    "application/json");
                  }
                }));
    server.Get(R"(/api/footprints/(\d{1,9})/crop\.png)",
               guarded([this, stroke_of](const httplib::Request& req, httplib::Response& res) {
                 const auto png = session.CropPng(stroke_of(req));
                 res.set_content(reinterpret_cast<const char*>(png.data()), png.size(), "image/png");
               }));
    server.Get(R"(/api/sheets/(\d{1,4})/preview\.jpg)",
               guarded([this, stroke_of](const httplib::Request& req, httplib::Response& res) {
                 const auto jpeg = session.SheetPreviewJpeg(stroke_of(req));
                 res.set_content(reinterpret_cast<const char*>(jpeg.data()), jpeg.size(), "image/jpeg");
               }));
    server.Get(R"(/([A-Za-z0-9._-]*))", [this](const httplib::Request& req, httplib::Response& res) {
      std::string name = req.matches[1].str();
      if (name.empty()) name = "index.html";
      if (!files.count(name)) {
        Fail(res, 404, "no such file: " + name);
        return;
      }
      std::ifstream in(fs::path(web_root) / name, std::ios::binary);
      std::ostringstream body;
      body << in.rdbuf();
      if (!in) {
        Fail(res, 404, "cannot read " + name);
        return;
      }
      res.set_content(body.str(), ContentType(name));
    });
    server.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (res.body.empty()) {
        res.set_content(ErrorJson(res.status == 413 ? "request too large"
                                                    : "no such page (HTTP " + std::to_string(res.status) + ")"),
                        "application/json");
      }
    });
  }
};

ReviewServer::ReviewServer(ReviewSession& session, const ReviewServerOptions& options)
    : impl_(std::make_unique<Impl>(session, options)) {}

ReviewServer::~ReviewServer() { Stop(); }

int ReviewServer::port() const { return impl_->port; }
const std::string& ReviewServer::token() const { return impl_->token; }

std::string ReviewServer::Url() const {
  return "http://" + HostPort(impl_->options.bind_address, impl_->port) + "/?token=" + impl_->token;
}

void ReviewServer::Run() { impl_->server.listen_after_bind(); }

void ReviewServer::Stop() { impl_->server.stop(); }

}  // namespace brushlab
