#include "calibration/review/review_server.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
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

// The media type of a Content-Type header, lower case, without parameters.
std::string MediaType(const std::string& content_type) {
  std::string type = content_type.substr(0, content_type.find(';'));
  type.erase(std::remove(type.begin(), type.end(), ' '), type.end());
  std::transform(type.begin(), type.end(), type.begin(), [](unsigned char c) { return std::tolower(c); });
  return type;
}

using Clock = std::chrono::steady_clock;

// Milliseconds left until `deadline`, at least 0.
int MillisecondsUntil(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return static_cast<int>(std::clamp<long long>(left, 0, 1 << 30));
}

bool WaitFor(int fd, short events, int timeout_ms) {
  pollfd p{fd, events, 0};
  for (;;) {
    const int n = ::poll(&p, 1, timeout_ms);
    if (n < 0 && errno == EINTR) continue;
    return n > 0;
  }
}

void SocketAddress(int fd, bool peer, std::string& ip, int& port) {
  sockaddr_storage address{};
  socklen_t length = sizeof(address);
  const int status = peer ? ::getpeername(fd, reinterpret_cast<sockaddr*>(&address), &length)
                          : ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  if (status != 0) return;
  std::array<char, NI_MAXHOST> host{};
  std::array<char, NI_MAXSERV> service{};
  if (::getnameinfo(reinterpret_cast<sockaddr*>(&address), length, host.data(), host.size(), service.data(),
                    service.size(), NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host.data();
    port = std::atoi(service.data());
  }
}

// One request's view of a connection: reads end (fail) at the request's
// deadline and after its byte budget (head and body), whatever httplib's
// parser asks for. httplib 0.11 reads a head byte by byte with a timeout per
// read only, lines of any length, and chunked bodies past the payload limit:
// a slow or endless client held a worker (and memory) for as long as it
// liked.
class BoundedSocketStream : public httplib::Stream {
 public:
  BoundedSocketStream(int fd, Clock::time_point deadline, std::size_t budget_bytes, int write_timeout_ms)
      : fd_(fd), deadline_(deadline), budget_(budget_bytes), write_timeout_ms_(write_timeout_ms) {}

  bool is_readable() const override {
    return offset_ < size_ || WaitFor(fd_, POLLIN, MillisecondsUntil(deadline_));
  }
  bool is_writable() const override { return WaitFor(fd_, POLLOUT, write_timeout_ms_); }

  ssize_t read(char* ptr, std::size_t size) override {
    if (offset_ == size_) {
      if (budget_ == 0 || !WaitFor(fd_, POLLIN, MillisecondsUntil(deadline_))) return -1;
      const ssize_t n = ::recv(fd_, buffer_.data(), std::min(buffer_.size(), budget_), 0);
      if (n <= 0) return n;
      budget_ -= static_cast<std::size_t>(n);
      offset_ = 0;
      size_ = static_cast<std::size_t>(n);
    }
    const std::size_t n = std::min(size, size_ - offset_);
    std::copy_n(buffer_.data() + offset_, n, ptr);
    offset_ += n;
    return static_cast<ssize_t>(n);
  }

  ssize_t write(const char* ptr, std::size_t size) override {
    if (!is_writable()) return -1;
    return ::send(fd_, ptr, size, MSG_NOSIGNAL);
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override { SocketAddress(fd_, true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { SocketAddress(fd_, false, ip, port); }
  socket_t socket() const override { return fd_; }

 private:
  int fd_;
  Clock::time_point deadline_;
  std::size_t budget_;
  int write_timeout_ms_;
  std::array<char, 4096> buffer_{};
  std::size_t offset_ = 0;
  std::size_t size_ = 0;
};

// Set by the pre-routing handler of the worker thread's current request
// when its connection must close after the answer (a refused request,
// whose body is never read).
thread_local bool close_connection_after_answer = false;

// httplib's server with its connection loop replaced by one that bounds
// each request (BoundedSocketStream) and closes refused connections.
class GuardedHttpServer : public httplib::Server {
 public:
  explicit GuardedHttpServer(const ReviewServerOptions& options) : options_(options) {}

 private:
  bool process_and_close_socket(socket_t sock) override {
    const auto head_timeout = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(options_.request_timeout_s));
    const std::size_t budget = options_.max_head_bytes + options_.max_body_bytes;
    const int write_timeout_ms = static_cast<int>(options_.write_timeout_s * 1000);
    bool ok = true;
    for (std::size_t count = keep_alive_max_count_; ok && count > 0 && svr_sock_ != INVALID_SOCKET; --count) {
      if (!WaitFor(sock, POLLIN, static_cast<int>(keep_alive_timeout_sec_ * 1000))) break;
      BoundedSocketStream stream(sock, Clock::now() + head_timeout, budget, write_timeout_ms);
      bool connection_closed = false;
      close_connection_after_answer = false;
      ok = process_request(stream, count == 1, connection_closed, nullptr) && !connection_closed &&
           !close_connection_after_answer;
    }
    // The answer may still be on its way while the client sends a body
    // nobody reads: stop sending, take in (a little of) what arrives, then
    // close, so that the client reads the answer instead of a reset.
    ::shutdown(sock, SHUT_WR);
    std::array<char, 4096> sink{};
    const auto drain_until = Clock::now() + std::chrono::milliseconds(200);
    for (std::size_t drained = 0; drained < (1u << 20) && WaitFor(sock, POLLIN, MillisecondsUntil(drain_until));) {
      const ssize_t n = ::recv(sock, sink.data(), sink.size(), 0);
      if (n <= 0) break;
      drained += static_cast<std::size_t>(n);
    }
    ::close(sock);
    return ok;
  }

  ReviewServerOptions options_;
};

}  // namespace

void ReviewServerOptions::Check() const {
  if (port < 0 || port > 65535) throw Error("--port must be 0..65535 (0 = any free port)");
  if (bind_address.empty()) throw Error("--bind must name an address");
  if (max_body_bytes < 1024) throw Error("the request size limit must be >= 1024 bytes");
  if (max_head_bytes < 1024) throw Error("the request head limit must be >= 1024 bytes");
  if (!(request_timeout_s > 0) || !(write_timeout_s > 0)) throw Error("the request timeouts must be > 0 s");
  if (worker_threads < 4) throw Error("the review server needs >= 4 worker threads");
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
  GuardedHttpServer server;
  int port = 0;
  std::string token;
  // The page's own path, "/s/<random hex>": the cookie is sent only under
  // it, so other servers on this machine (cookies do not tell ports apart)
  // never receive the token.
  std::string page_path;
  std::string web_root;
  // The files the page may ask for, by exact name.
  std::set<std::string> files;
  std::set<std::string> allowed_hosts;

  Impl(ReviewSession& s, const ReviewServerOptions& o) : session(s), options(o), server(o) {
    options.Check();
    token = options.token.empty() ? RandomToken() : options.token;
    page_path = "/s/" + RandomToken().substr(0, 16);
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
    server.set_read_timeout(static_cast<time_t>(std::ceil(options.request_timeout_s)), 0);
    server.set_write_timeout(static_cast<time_t>(std::ceil(options.write_timeout_s)), 0);
    server.set_keep_alive_max_count(100);
    // A browser keeps up to six idle connections per tab, each holding a
    // worker while it waits: enough workers for a few tabs and a few slow
    // or hostile clients (each held at most request_timeout_s per request),
    // and idle connections closed soon.
    server.set_keep_alive_timeout(2);
    const int workers = options.worker_threads;
    server.new_task_queue = [workers] { return new httplib::ThreadPool(static_cast<std::size_t>(workers)); };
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

  // `pattern` at the server's root (requests with ?token=) and under the
  // page's path (the page's own requests, with the cookie).
  std::string Route(const std::string& pattern) const { return "(?:" + page_path + ")?" + pattern; }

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
      // Every refusal is answered at once, before any body is read, and the
      // connection closed (its body, if any, is never read).
      const auto refuse = [&](int status, const std::string& message) {
        Fail(res, status, message);
        res.set_header("Connection", "close");
        close_connection_after_answer = true;
        return httplib::Server::HandlerResponse::Handled;
      };
      if (!HostAllowed(req.get_header_value("Host"))) {
        return refuse(421, "this server answers only to " + *allowed_hosts.begin() + " (Host header '" +
                               req.get_header_value("Host") + "' refused)");
      }
      if (req.path.rfind("/s/", 0) == 0 && req.path.compare(0, page_path.size() + 1, page_path + "/") != 0) {
        return refuse(404, "no such page");
      }
      const bool query_ok = req.has_param("token") && SameSecret(req.get_param_value("token"), token);
      const bool cookie_ok = SameSecret(CookieValue(req.get_header_value("Cookie"), CookieName()), token);
      if (!query_ok && !cookie_ok) {
        return refuse(403, "missing or wrong token: open the address brushlab review printed");
      }
      if (req.method != "GET" && req.method != "HEAD") {
        // A page of another origin (another port of this machine is one)
        // may send a form or a no-cors fetch with the cookie: a browser
        // names the sender in Origin and Sec-Fetch-Site.
        const std::string origin = req.get_header_value("Origin");
        if (!origin.empty() && origin != "http://" + req.get_header_value("Host")) {
          return refuse(403, "an edit from another page (Origin " + origin + ") is refused");
        }
        const std::string site = req.get_header_value("Sec-Fetch-Site");
        if (!site.empty() && site != "same-origin" && site != "none") {
          return refuse(403, "an edit from another page (Sec-Fetch-Site " + site + ") is refused");
        }
        if (MediaType(req.get_header_value("Content-Type")) != "application/json") {
          return refuse(415, "an edit must be sent as application/json");
        }
      }
      if (req.has_header("Transfer-Encoding")) {
        return refuse(411, "a request body must come with its Content-Length (no Transfer-Encoding)");
      }
      if (req.has_header("Content-Length")) {
        const std::string length = req.get_header_value("Content-Length");
        if (length.empty() || length.size() > 18 || length.find_first_not_of("0123456789") != std::string::npos) {
          return refuse(400, "Content-Length '" + length + "' is not a number of bytes");
        }
        if (std::stoull(length) > options.max_body_bytes) {
          return refuse(413, "request too large: " + length + " bytes, the limit is " +
                                 std::to_string(options.max_body_bytes));
        }
      }
      if (query_ok && req.method == "GET" && req.path == "/") {
        // The printed address: the token becomes a cookie of the page's own
        // path, and the page is served from there.
        res.status = 303;
        res.set_header("Location", page_path + "/");
        res.set_header("Set-Cookie", CookieName() + "=" + token + "; Path=" + page_path +
                                         "/; HttpOnly; SameSite=Strict");
        res.set_content("", "text/plain");
        return httplib::Server::HandlerResponse::Handled;
      }
      if (query_ok) {
        res.set_header("Set-Cookie", CookieName() + "=" + token + "; Path=" + page_path +
                                         "/; HttpOnly; SameSite=Strict");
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

    server.Get(Route("/api/session"), guarded([this](const httplib::Request&, httplib::Response& res) {
                 res.set_content(session.SessionJson(), "application/json");
               }));
    server.Get(Route(R"(/api/footprints/(\d{1,9}))"),
               guarded([this, stroke_of](const httplib::Request& req, httplib::Response& res) {
                 res.set_content(session.FootprintJson(stroke_of(req)), "application/json");
               }));
    server.Post(Route(R"(/api/footprints/(\d{1,9}))"),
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
    server.Get(Route(R"(/api/footprints/(\d{1,9})/crop\.png)"),
               guarded([this, stroke_of](const httplib::Request& req, httplib::Response& res) {
                 const auto png = session.CropPng(stroke_of(req));
                 res.set_content(reinterpret_cast<const char*>(png.data()), png.size(), "image/png");
               }));
    server.Get(Route(R"(/api/sheets/(\d{1,4})/preview\.jpg)"),
               guarded([this, stroke_of](const httplib::Request& req, httplib::Response& res) {
                 const auto jpeg = session.SheetPreviewJpeg(stroke_of(req));
                 res.set_content(reinterpret_cast<const char*>(jpeg.data()), jpeg.size(), "image/jpeg");
               }));
    server.Get(Route(R"(/([A-Za-z0-9._-]*))"), [this](const httplib::Request& req, httplib::Response& res) {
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
