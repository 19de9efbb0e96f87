// The review server's HTTP API, spoken to with httplib's client as the page
// does: the security rules (token, Host, static files, sizes), corrections
// landing in the session's log with the same result as `brushlab correct`
// and the footprint construction, stale revisions, restarts.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>

#include "calibration/corrections.h"
#include "calibration/review/review_server.h"
#include "calibration/review/review_session.h"
#include "datasets/error.h"
#include "datasets/footprint.h"
#include "datasets/model_file.h"
#include "datasets/review_requests.h"
#include "datasets/session.h"
#include "datasets/session_journal.h"
#include "modeling/footprint_model.h"
#include "modeling/model_io.h"
#include "tests/calibrated_session.h"
#include "tests/test_support.h"

// After Eigen (modeling/): httplib.h brings <resolv.h>, whose `_res` macro
// breaks Eigen's headers.
#include <httplib.h>

namespace brushlab {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// A review server on a free loopback port, serving in a thread.
struct Running {
  std::unique_ptr<ReviewSession> session;
  std::unique_ptr<ReviewServer> server;
  std::thread thread;

  explicit Running(const std::string& path, ReviewServerOptions options = {}) {
    session = std::make_unique<ReviewSession>(path);
    options.port = 0;
    server = std::make_unique<ReviewServer>(*session, options);
    thread = std::thread([this] { server->Run(); });
  }
  ~Running() {
    server->Stop();
    thread.join();
  }
  httplib::Client Client() const {
    httplib::Client client("127.0.0.1", server->port());
    client.set_connection_timeout(5, 0);
    return client;
  }
  std::string Q(const std::string& path) const {
    return path + (path.find('?') == std::string::npos ? "?" : "&") + "token=" + server->token();
  }
};

class ReviewServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = dir_.File("s.h5");
    fs::copy_file(test::SharedCalibratedSession(), path_);
    const h5::File file = OpenSessionFile(path_);
    automatic_ = *ReadAutoFootprints(file);
    outlines_ = ReadOutlines(file, automatic_.size());
    // The footprints the review lists: the plan's grid strokes, not its
    // registration marks.
    const Plan plan = ReadPlan(file);
    ASSERT_EQ(plan.strokes.size(), automatic_.size());
    for (std::size_t s = 0; s < plan.strokes.size(); ++s) {
      (plan.strokes[s].role == StrokeRole::kGrid ? footprints_ : marks_).push_back(s);
    }
    ASSERT_FALSE(marks_.empty()) << "the test session's default plan has registration marks";
    for (std::size_t s : footprints_) {
      if (std::isfinite(automatic_.vertices_mm[s * 16]) && outlines_[s].size() > 10) {
        stroke_ = static_cast<int>(s);
        break;
      }
    }
    ASSERT_GE(stroke_, 0) << "the test session has no footprint with an outline";
  }

  Point2 AutoVertex(int k) const {
    const std::size_t s = static_cast<std::size_t>(stroke_);
    return {automatic_.vertices_mm[(s * 8 + static_cast<std::size_t>(k)) * 2],
            automatic_.vertices_mm[(s * 8 + static_cast<std::size_t>(k)) * 2 + 1]};
  }

  static std::string Move(long revision, int vertex, Point2 p) {
    return Json{{"revision", revision}, {"action", "move"}, {"vertex", vertex}, {"u_mm", p.u}, {"v_mm", p.v}}.dump();
  }

  std::vector<CorrectionRecord> Log() const { return ReadCorrectionLog(OpenSessionFile(path_)); }

  test::TempDir dir_;
  std::string path_;
  AutoFootprints automatic_;
  std::vector<std::vector<Point2>> outlines_;
  // Rows of /plan/strokes: the grid's footprints, the registration marks.
  std::vector<std::size_t> footprints_, marks_;
  int stroke_ = -1;
};

TEST_F(ReviewServerTest, EveryRequestNeedsTheToken) {
  Running r(path_);
  httplib::Client client = r.Client();
  for (const std::string target : {"/", "/index.html", "/review.js", "/api/session", "/api/footprints/0"}) {
    auto res = client.Get(target);
    ASSERT_TRUE(res) << target;
    EXPECT_EQ(res->status, 403) << target;
    res = client.Get(target + "?token=0123456789abcdef0123456789abcdef");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 403) << target;
  }
  auto res = client.Post("/api/footprints/" + std::to_string(stroke_), Move(0, 3, AutoVertex(2)), "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 403);
  EXPECT_TRUE(Log().empty());

  // The printed address sends the browser to the page's own path, with the
  // token as a cookie of that path only: servers on other ports of this
  // machine (cookies do not tell ports apart) never receive it.
  res = client.Get(r.Q("/"));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 303);
  const std::string page = res->get_header_value("Location");
  ASSERT_EQ(page.rfind("/s/", 0), 0u) << page;
  EXPECT_EQ(page.find(r.server->token()), std::string::npos);
  const std::string cookie = res->get_header_value("Set-Cookie");
  ASSERT_NE(cookie.find(r.server->token()), std::string::npos);
  EXPECT_NE(cookie.find("; Path=" + page + ";"), std::string::npos) << cookie;
  const std::string pair = cookie.substr(0, cookie.find(';'));
  res = client.Get(page, {{"Cookie", pair}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_NE(res->body.find("<html"), std::string::npos);
  // The page's later requests carry the cookie.
  res = client.Get(page + "api/session", {{"Cookie", pair}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(Json::parse(res->body)["strokes"], automatic_.size());
  // Another session path is not the page's.
  res = client.Get("/s/0123456789abcdef/api/session", {{"Cookie", pair}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
}

TEST_F(ReviewServerTest, OtherHostHeadersAreRefused) {
  Running r(path_);
  httplib::Client client = r.Client();
  const std::string port = std::to_string(r.server->port());
  for (const std::string& host : std::vector<std::string>{"attacker.example:" + port, "attacker.example", "127.0.0.1",
                                  "127.0.0.1:1", "10.0.0.1:" + port}) {
    const auto res = client.Get(r.Q("/api/session"), {{"Host", host}});
    ASSERT_TRUE(res) << host;
    EXPECT_EQ(res->status, 421) << host;
    EXPECT_EQ(res->body.find("footprints"), std::string::npos);
  }
  for (const std::string& host : std::vector<std::string>{"127.0.0.1:" + port, "localhost:" + port}) {
    const auto res = client.Get(r.Q("/api/session"), {{"Host", host}});
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << host;
  }
}

TEST_F(ReviewServerTest, OnlyThePagesFilesAreServed) {
  Running r(path_);
  httplib::Client client = r.Client();
  // Files beside and above the web folder, reached in every spelling.
  for (const std::string target :
       {"/../review_session.cc", "/%2e%2e/review_session.cc", "/..%2freview_session.cc",
        "/%2e%2e%2f%2e%2e%2fCMakeLists.txt", "/web/../../CMakeLists.txt", "/review_session.cc",
        "/./index.html/../../review_server.h", "/..", "/.%2e/CMakeLists.txt", "//etc/passwd",
        "/%2fetc%2fpasswd", "/index.html%00.js"}) {
    const auto res = client.Get(r.Q(target));
    ASSERT_TRUE(res) << target;
    EXPECT_NE(res->status, 200) << target;
    EXPECT_GE(res->status, 400) << target;
    EXPECT_EQ(res->body.find("#include"), std::string::npos) << target;
    EXPECT_EQ(res->body.find("root:"), std::string::npos) << target;
  }
  for (const std::string name : {"index.html", "review.js", "review.css"}) {
    const auto res = client.Get(r.Q("/" + name));
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << name;
  }
}

TEST_F(ReviewServerTest, OversizedAndMalformedRequestsWriteNothing) {
  Running r(path_);
  httplib::Client client = r.Client();
  const std::string target = r.Q("/api/footprints/" + std::to_string(stroke_));
  Json big = Json::parse(Move(0, 3, AutoVertex(2)));
  big["note"] = std::string(200 * 1024, 'x');
  auto res = client.Post(target, big.dump(), "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 413);
  for (const std::string& body :
       {std::string("{not json"), std::string("[]"), std::string("{\"action\":\"move\"}"),
        Json{{"revision", 0}, {"action", "move"}, {"vertex", 9}, {"u_mm", 0}, {"v_mm", 0}}.dump(),
        // 2^32 + 3 must not wrap to vertex 3, nor 2^64 - 1 to revision -1.
        Json{{"revision", 0}, {"action", "move"}, {"vertex", 4294967299u}, {"u_mm", AutoVertex(2).u},
             {"v_mm", AutoVertex(2).v}}.dump(),
        Json{{"revision", 18446744073709551615u}, {"action", "reject"}}.dump(),
        Json{{"revision", 0}, {"action", "move"}, {"vertex", 3}, {"u_mm", "a"}, {"v_mm", 0}}.dump(),
        Json{{"revision", 0}, {"action", "move"}, {"vertex", 3}, {"u_mm", 80.0}, {"v_mm", 80.0}}.dump(),
        Json{{"revision", 0}, {"action", "explode"}}.dump(),
        Json{{"revision", 0}, {"action", "restore"}, {"state", {{"moved", {{"12", {0, 0}}}}}}}.dump()}) {
    res = client.Post(target, body, "application/json");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 400) << body;
    EXPECT_NE(Json::parse(res->body)["error"].get<std::string>(), "") << body;
  }
  res = client.Post(r.Q("/api/footprints/99999"), Move(0, 3, AutoVertex(2)), "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
  EXPECT_TRUE(Log().empty());
}

// A raw connection to the server, for what httplib's client does not send
// (chunked bodies, slow heads, a body that never comes).
class RawConnection {
 public:
  explicit RawConnection(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0;
  }
  ~RawConnection() { ::close(fd_); }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  bool connected() const { return connected_; }
  // False once the server has closed the connection (or reset it).
  bool Send(const std::string& bytes) {
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size());
  }
  // What the server sends until it closes, or until `timeout_s` passes
  // without a byte; `closed` says which.
  std::string Receive(double timeout_s, bool* closed = nullptr) {
    timeval tv{static_cast<time_t>(timeout_s), static_cast<suseconds_t>(std::fmod(timeout_s, 1.0) * 1e6)};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    std::string out;
    char buffer[4096];
    for (;;) {
      const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
      if (n > 0) {
        out.append(buffer, static_cast<std::size_t>(n));
        continue;
      }
      if (closed) *closed = n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK);
      return out;
    }
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

// The status code of a raw HTTP answer, -1 if none.
int StatusOf(const std::string& answer) {
  if (answer.rfind("HTTP/1.1 ", 0) != 0 || answer.size() < 12) return -1;
  return std::atoi(answer.substr(9, 3).c_str());
}

TEST_F(ReviewServerTest, EditsFromOtherPagesAreRefused) {
  Running r(path_);
  httplib::Client client = r.Client();
  const std::string target = r.Q("/api/footprints/" + std::to_string(stroke_));
  const std::string port = std::to_string(r.server->port());
  const std::string edit = Move(0, 3, {AutoVertex(2).u - 0.1, AutoVertex(2).v});
  // A page of another origin (another port of this machine included) that
  // has the session's cookie sends it along with a form or a no-cors fetch.
  for (const httplib::Headers& headers : std::vector<httplib::Headers>{
           {{"Origin", "http://evil.example"}},
           {{"Origin", "http://127.0.0.1:1"}},
           {{"Origin", "null"}},
           {{"Sec-Fetch-Site", "same-site"}},
           {{"Sec-Fetch-Site", "cross-site"}}}) {
    const auto res = client.Post(target, headers, edit, "application/json");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 403) << headers.begin()->first << ": " << headers.begin()->second;
  }
  // A form's or a simple fetch's content type needs no CORS preflight.
  for (const std::string type : {"text/plain", "application/x-www-form-urlencoded", "multipart/form-data"}) {
    const auto res = client.Post(target, edit, type);
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 415) << type;
  }
  EXPECT_TRUE(Log().empty());
  EXPECT_EQ(Json::parse(r.session->FootprintJson(stroke_))["revision"], 0);
  // The page itself: its own origin, same-origin fetch, JSON.
  const auto res = client.Post(target, {{"Origin", "http://127.0.0.1:" + port}, {"Sec-Fetch-Site", "same-origin"}},
                               edit, "application/json; charset=utf-8");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(Json::parse(r.session->FootprintJson(stroke_))["revision"], 1);
}

TEST_F(ReviewServerTest, BodiesBeyondTheLimitAreRefusedBeforeTheyAreRead) {
  Running r(path_);
  const std::string host = "Host: 127.0.0.1:" + std::to_string(r.server->port()) + "\r\n";
  const std::string head = "POST " + r.Q("/api/footprints/" + std::to_string(stroke_)) + " HTTP/1.1\r\n" + host +
                           "Content-Type: application/json\r\n";
  {
    // A valid edit padded with 256 KiB of JSON white space, chunked: the
    // 64 KiB limit holds whatever the framing.
    RawConnection c(r.server->port());
    ASSERT_TRUE(c.connected());
    const std::string body = Move(0, 3, {AutoVertex(2).u - 0.1, AutoVertex(2).v}) + std::string(256 << 10, ' ');
    std::string chunked;
    for (std::size_t at = 0; at < body.size(); at += 8192) {
      const std::string piece = body.substr(at, 8192);
      char size[16];
      std::snprintf(size, sizeof(size), "%zx\r\n", piece.size());
      chunked += size + piece + "\r\n";
    }
    chunked += "0\r\n\r\n";
    c.Send(head + "Transfer-Encoding: chunked\r\n\r\n");
    c.Send(chunked);
    EXPECT_EQ(StatusOf(c.Receive(10)), 411);
  }
  {
    // A declared 400 MB body that never comes: answered at once, not after
    // a read timeout (a client would wait that long with nothing sent).
    RawConnection c(r.server->port());
    ASSERT_TRUE(c.connected());
    c.Send(head + "Content-Length: 400000000\r\n\r\n");
    bool closed = false;
    const std::string answer = c.Receive(3, &closed);
    EXPECT_EQ(StatusOf(answer), 413) << answer;
    EXPECT_TRUE(closed);
  }
  {
    // Without the token, a request is refused without waiting for its body.
    RawConnection c(r.server->port());
    ASSERT_TRUE(c.connected());
    c.Send("POST /api/footprints/0 HTTP/1.1\r\n" + host + "Content-Type: application/json\r\n"
           "Content-Length: 60000\r\n\r\n");
    EXPECT_EQ(StatusOf(c.Receive(3)), 403);
  }
  EXPECT_TRUE(Log().empty());
  EXPECT_EQ(Json::parse(r.session->FootprintJson(stroke_))["revision"], 0);
}

TEST_F(ReviewServerTest, SlowClientsDoNotStarveThePage) {
  ReviewServerOptions options;
  options.request_timeout_s = 2;
  Running r(path_, options);
  const std::string host = "Host: 127.0.0.1:" + std::to_string(r.server->port()) + "\r\n";
  // Clients without the token that send their request head a byte at a time.
  std::vector<std::unique_ptr<RawConnection>> slow;
  for (int i = 0; i < 32; ++i) {
    slow.push_back(std::make_unique<RawConnection>(r.server->port()));
    ASSERT_TRUE(slow.back()->connected());
    slow.back()->Send("GET /api/session HTTP/1.1\r\n" + host + "X-Slow: ");
  }
  std::atomic<bool> stop{false};
  std::atomic<int> cut{0};
  std::thread trickle([&] {
    std::vector<bool> open(slow.size(), true);
    while (!stop) {
      for (std::size_t i = 0; i < slow.size(); ++i) {
        if (open[i] && !slow[i]->Send("a")) {
          open[i] = false;
          ++cut;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  httplib::Client client = r.Client();
  client.set_read_timeout(5, 0);
  const auto res = client.Get(r.Q("/api/session"));
  // The slow heads are cut off once their time is up (the trickle then
  // finds the connection closed).
  for (int waited = 0; cut < static_cast<int>(slow.size()) && waited < 200; ++waited) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  stop = true;
  trickle.join();
  ASSERT_TRUE(res) << "the page's request was not answered while slow clients were connected";
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(cut, static_cast<int>(slow.size()));
}

TEST_F(ReviewServerTest, MovingTheTipIsTheCorrectionOfBrushlabCorrect) {
  // What `brushlab correct` does with the same move, on a copy.
  const std::string reference = dir_.File("reference.h5");
  fs::copy_file(path_, reference);
  const Point2 tip{AutoVertex(0).u + 0.15, AutoVertex(0).v + 0.4};
  {
    SessionWriter writer(reference);
    Correction c;
    c.stroke = stroke_;
    c.vertex = 1;
    c.u_mm = tip.u;
    c.v_mm = tip.v;
    writer.Commit([&](h5::File& file) { ApplyCorrections(file, {c}, "operator"); });
  }
  {
    Running r(path_);
    httplib::Client client = r.Client();
    const auto res = client.Post(r.Q("/api/footprints/" + std::to_string(stroke_)), Move(0, 1, tip),
                                 "application/json");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    const Json footprint = Json::parse(res->body);
    EXPECT_EQ(footprint["revision"], 1);
    EXPECT_EQ(footprint["source"], "corrected");
    EXPECT_EQ(footprint["history"].size(), 1u);
  }
  const h5::File file = OpenSessionFile(path_);
  const auto log = ReadCorrectionLog(file);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].stroke, stroke_);
  EXPECT_EQ(log[0].vertex, 1);
  EXPECT_DOUBLE_EQ(log[0].old_u_mm, AutoVertex(0).u);
  EXPECT_DOUBLE_EQ(log[0].new_u_mm, tip.u);
  EXPECT_DOUBLE_EQ(log[0].new_v_mm, tip.v);
  const auto final_footprints = ReadFinalFootprints(file);
  const auto expected_file = ReadFinalFootprints(OpenSessionFile(reference));
  // The ground truth: the construction from the outline with the new tip
  // and the automatic bottom.
  const auto constructed = ConstructVertices(outlines_[static_cast<std::size_t>(stroke_)], tip, AutoVertex(4));
  ASSERT_TRUE(constructed);
  const std::size_t s = static_cast<std::size_t>(stroke_);
  for (int k = 0; k < 8; ++k) {
    const std::size_t at = (s * 8 + static_cast<std::size_t>(k)) * 2;
    EXPECT_NEAR(final_footprints->vertices_mm[at], (*constructed)[static_cast<std::size_t>(k)].u, 1e-9) << k;
    EXPECT_NEAR(final_footprints->vertices_mm[at + 1], (*constructed)[static_cast<std::size_t>(k)].v, 1e-9) << k;
    EXPECT_EQ(final_footprints->vertices_mm[at], expected_file->vertices_mm[at]);
    EXPECT_EQ(final_footprints->vertices_mm[at + 1], expected_file->vertices_mm[at + 1]);
  }
  // Vertices 2-4 and 6-8 moved with the tip.
  EXPECT_GT(std::abs(final_footprints->vertices_mm[(s * 8 + 2) * 2 + 1] - AutoVertex(2).v), 0.05);
  // The automatic result is untouched.
  const auto automatic = ReadAutoFootprints(file);
  ASSERT_EQ(automatic->vertices_mm.size(), automatic_.vertices_mm.size());
  EXPECT_EQ(std::memcmp(automatic->vertices_mm.data(), automatic_.vertices_mm.data(),
                        automatic_.vertices_mm.size() * sizeof(double)), 0);
}

TEST_F(ReviewServerTest, AnEditOnAStaleRevisionIsRefused) {
  Running r(path_);
  httplib::Client client = r.Client();
  const std::string target = r.Q("/api/footprints/" + std::to_string(stroke_));
  const Point2 p3 = AutoVertex(2);
  // Two tabs both loaded revision 0.
  auto first = client.Post(target, Move(0, 3, {p3.u - 0.2, p3.v}), "application/json");
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, 200) << first->body;
  auto second = client.Post(target, Move(0, 3, {p3.u - 0.4, p3.v}), "application/json");
  ASSERT_TRUE(second);
  EXPECT_EQ(second->status, 409);
  const Json conflict = Json::parse(second->body);
  EXPECT_NE(conflict["error"].get<std::string>().find("changed elsewhere"), std::string::npos);
  EXPECT_EQ(conflict["footprint"]["revision"], 1);
  // The revision counted the edit while it was only in the journal.
  EXPECT_EQ(r.session->UnfoldedEdits(), 1u);
  r.session->FoldJournal();
  EXPECT_EQ(r.session->UnfoldedEdits(), 0u);
  const auto log = Log();
  ASSERT_EQ(log.size(), 1u);
  EXPECT_DOUBLE_EQ(log[0].new_u_mm, p3.u - 0.2);
  // On the latest revision it goes through.
  second = client.Post(target, Move(1, 3, {p3.u - 0.4, p3.v}), "application/json");
  ASSERT_TRUE(second);
  EXPECT_EQ(second->status, 200);
  r.session->FoldJournal();
  EXPECT_EQ(Log().size(), 2u);
}

TEST_F(ReviewServerTest, VerdictsUndoAndARestartKeepTheState) {
  const std::string target = "/api/footprints/" + std::to_string(stroke_);
  Json before, after_edits;
  {
    Running r(path_);
    httplib::Client client = r.Client();
    auto res = client.Get(r.Q(target));
    ASSERT_TRUE(res);
    before = Json::parse(res->body);
    EXPECT_EQ(before["source"], "auto");
    EXPECT_EQ(before["status"], "to_review");
    res = client.Post(r.Q(target), Move(0, 5, {AutoVertex(4).u + 0.1, AutoVertex(4).v - 0.3}), "application/json");
    ASSERT_EQ(res->status, 200) << res->body;
    res = client.Post(r.Q(target), Json{{"revision", 1}, {"action", "flag"}, {"note", "bottom unclear"}}.dump(),
                      "application/json");
    ASSERT_EQ(res->status, 200) << res->body;
    after_edits = Json::parse(res->body);
    EXPECT_EQ(after_edits["status"], "flagged");
    EXPECT_EQ(after_edits["state"]["note"], "bottom unclear");
    res = client.Post(r.Q("/api/footprints/" + std::to_string((stroke_ + 1) % 6)),
                      Json{{"revision", 0}, {"action", "reject"}}.dump(), "application/json");
    ASSERT_EQ(res->status, 200) << res->body;
  }
  // A new server on the same file shows the same state.
  {
    Running r(path_);
    httplib::Client client = r.Client();
    auto res = client.Get(r.Q(target));
    ASSERT_TRUE(res);
    Json again = Json::parse(res->body);
    EXPECT_EQ(again["vertices"], after_edits["vertices"]);
    EXPECT_EQ(again["state"], after_edits["state"]);
    EXPECT_EQ(again["revision"], 2);
    res = client.Get(r.Q("/api/session"));
    const Json counts = Json::parse(res->body)["counts"];
    EXPECT_EQ(counts["flagged"], 1);
    EXPECT_EQ(counts["rejected"], 1);
    // Undo everything: back to the automatic footprint.
    res = client.Post(r.Q(target), Json{{"revision", 2}, {"action", "restore"}, {"state", before["state"]}}.dump(),
                      "application/json");
    ASSERT_EQ(res->status, 200) << res->body;
    again = Json::parse(res->body);
    EXPECT_EQ(again["source"], "auto");
    EXPECT_EQ(again["status"], "to_review");
    EXPECT_EQ(again["vertices"], before["auto_vertices"]);
  }
  const auto final_footprints = ReadFinalFootprints(OpenSessionFile(path_));
  EXPECT_EQ(final_footprints->source[static_cast<std::size_t>(stroke_)], FootprintSource::kAuto);
  EXPECT_EQ(final_footprints->source[static_cast<std::size_t>((stroke_ + 1) % 6)], FootprintSource::kRejected);
  // The log kept every step.
  EXPECT_GE(Log().size(), 5u);
}

TEST_F(ReviewServerTest, UndoingARejectionGivesTheFootprintBack) {
  ReviewSession session(path_);
  const auto edit = [&](const Json& body) { return Json::parse(session.Edit(stroke_, body.dump())); };
  const Json flagged = edit({{"revision", 0}, {"action", "flag"}, {"note", "look again"}});
  const Json rejected = edit({{"revision", 1}, {"action", "reject"}});
  EXPECT_EQ(rejected["source"], "rejected");
  EXPECT_EQ(rejected["vertices"][0], nullptr);
  const Json back = edit({{"revision", 2}, {"action", "restore"}, {"state", flagged["state"]}});
  EXPECT_EQ(back["status"], "flagged");
  EXPECT_EQ(back["source"], "auto");
  EXPECT_EQ(back["vertices"], back["auto_vertices"]);
  EXPECT_EQ(back["state"]["note"], "look again");
  session.FoldJournal();
  const auto final_footprints = ReadFinalFootprints(OpenSessionFile(path_));
  EXPECT_EQ(final_footprints->source[static_cast<std::size_t>(stroke_)], FootprintSource::kAuto);
  // Nothing to change: nothing written.
  edit({{"revision", 3}, {"action", "restore"}, {"state", back["state"]}});
  EXPECT_EQ(session.UnfoldedEdits(), 0u);
  EXPECT_EQ(Log().size(), 3u);
}

TEST_F(ReviewServerTest, TheCommitterFoldsTheJournalInWhenEditsPause) {
  ReviewSessionOptions options;
  options.fold_idle_s = 0.05;
  options.fold_max_delay_s = 0.2;
  ReviewSession session(path_, options);
  session.Edit(stroke_, Json{{"revision", 0}, {"action", "accept"}}.dump());
  for (int i = 0; i < 600 && session.UnfoldedEdits() > 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(session.UnfoldedEdits(), 0u);
  ASSERT_EQ(Log().size(), 1u);
  EXPECT_EQ(Log()[0].vertex, kCodeAccept);
  EXPECT_FALSE(fs::exists(JournalPath(path_)));
}

TEST_F(ReviewServerTest, AServerKilledBeforeFoldingLosesNothing) {
  const Point2 tip{AutoVertex(0).u + 0.15, AutoVertex(0).v + 0.4};
  const int other = (stroke_ + 1) % 6;
  // What `brushlab correct` makes of the same edits, on a copy.
  const std::string reference = dir_.File("reference.h5");
  fs::copy_file(path_, reference);
  {
    Correction move, reject;
    move.stroke = stroke_, move.vertex = 1, move.u_mm = tip.u, move.v_mm = tip.v;
    reject.stroke = other, reject.vertex = kCodeReject, reject.note = "ink blot";
    SessionWriter writer(reference);
    writer.Commit([&](h5::File& file) { ApplyCorrections(file, {move, reject}, "operator"); });
  }
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // As kill -9 of the server: the edits are answered (journaled), never
    // folded, no destructor runs.
    int status = 1;
    try {
      ReviewSessionOptions options;
      options.fold_idle_s = options.fold_max_delay_s = 3600;
      ReviewSession session(path_, options);
      session.Edit(stroke_, Move(0, 1, tip));
      session.Edit(other, Json{{"revision", 0}, {"action", "reject"}, {"note", "ink blot"}}.dump());
      status = 0;
      ::_exit(status);
    } catch (...) {
    }
    ::_exit(status);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  // Not in the file yet: in the journal.
  EXPECT_TRUE(Log().empty());
  EXPECT_EQ(ReadJournal(JournalPath(path_)).size(), 2u);
  // The next writer of the session (here `brushlab correct`'s) folds them in
  // first, through the same log.
  { SessionWriter writer(path_); }
  EXPECT_FALSE(fs::exists(JournalPath(path_)));
  const auto log = Log();
  const auto expected = ReadCorrectionLog(OpenSessionFile(reference));
  ASSERT_EQ(log.size(), 2u);
  for (std::size_t i = 0; i < log.size(); ++i) {
    EXPECT_EQ(log[i].stroke, expected[i].stroke);
    EXPECT_EQ(log[i].vertex, expected[i].vertex);
    const auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
    EXPECT_TRUE(same(log[i].new_u_mm, expected[i].new_u_mm)) << i;
    EXPECT_TRUE(same(log[i].new_v_mm, expected[i].new_v_mm)) << i;
    EXPECT_TRUE(same(log[i].old_u_mm, expected[i].old_u_mm)) << i;
    EXPECT_EQ(log[i].note, expected[i].note);
  }
  const auto final_footprints = ReadFinalFootprints(OpenSessionFile(path_));
  const auto expected_final = ReadFinalFootprints(OpenSessionFile(reference));
  EXPECT_EQ(final_footprints->source, expected_final->source);
  for (std::size_t i = 0; i < expected_final->vertices_mm.size(); ++i) {
    const double a = final_footprints->vertices_mm[i], b = expected_final->vertices_mm[i];
    EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << "coordinate " << i;
  }
  // A review started afterwards shows the same state.
  ReviewSession again(path_);
  const Json footprint = Json::parse(again.FootprintJson(stroke_));
  EXPECT_EQ(footprint["revision"], 1);
  EXPECT_EQ(footprint["source"], "corrected");
}

TEST_F(ReviewServerTest, APortInUseIsAClearError) {
  ReviewSession session(path_);
  ReviewServerOptions options;
  options.port = 0;
  ReviewServer first(session, options);
  options.port = first.port();
  try {
    ReviewServer second(session, options);
    FAIL() << "a second server took port " << options.port;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("in use"), std::string::npos) << e.what();
  }
}

TEST_F(ReviewServerTest, ASessionWithoutCalibrationSaysWhatToRun) {
  const std::string bare = dir_.File("bare.h5");
  CreateSessionFile(bare, {}, ReadPlan(OpenSessionFile(path_)));
  Running r(bare);
  httplib::Client client = r.Client();
  const auto res = client.Get(r.Q("/api/session"));
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  const Json session = Json::parse(res->body);
  EXPECT_EQ(session["calibrated"], false);
  EXPECT_NE(session["message"].get<std::string>().find("brushlab calibrate"), std::string::npos);
  const auto edit = client.Post(r.Q("/api/footprints/0"), Json{{"revision", 0}, {"action", "reject"}}.dump(),
                                "application/json");
  ASSERT_TRUE(edit);
  EXPECT_EQ(edit->status, 404);
}

TEST_F(ReviewServerTest, TheFlagsReasonsAreServedWithTheFlags) {
  // As calibration stored them: "" exactly where there is no flag.
  {
    ReviewSession session(path_);
    const Json all = Json::parse(session.SessionJson());
    ASSERT_EQ(automatic_.flag_reasons.size(), automatic_.size());
    ASSERT_EQ(all["footprints"].size(), footprints_.size());
    for (std::size_t k = 0; k < footprints_.size(); ++k) {
      const std::size_t s = footprints_[k];
      EXPECT_EQ(automatic_.flags[s] == 0, automatic_.flag_reasons[s].empty()) << "stroke " << s;
      const Json footprint = Json::parse(session.FootprintJson(static_cast<int>(s)));
      EXPECT_EQ(footprint["flag_reasons"], automatic_.flag_reasons[s]) << "stroke " << s;
      EXPECT_EQ(all["footprints"][k]["stroke"], s);
      EXPECT_EQ(all["footprints"][k]["flag_reasons"], automatic_.flag_reasons[s]) << "stroke " << s;
    }
  }
  // Any text reaches the page unchanged (the page shows it as text).
  const std::string text = "ragged <b>outline</b> & \"tip\" 0.2 mm; d\u00e9j\u00e0 vu </script>";
  {
    SessionWriter writer(path_);
    writer.Commit([&](h5::File& file) {
      std::vector<std::string> reasons(automatic_.size());
      reasons[static_cast<std::size_t>(stroke_)] = text;
      file.OpenGroup("/footprints/auto").WriteStrings("flag_reasons", reasons);
    });
  }
  {
    Running r(path_);
    httplib::Client client = r.Client();
    const auto res = client.Get(r.Q("/api/footprints/" + std::to_string(stroke_)));
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200);
    EXPECT_EQ(Json::parse(res->body)["flag_reasons"], text);
  }
  // A session calibrated before the reasons were stored: served as "".
  {
    SessionWriter writer(path_);
    writer.Commit([&](h5::File& file) { file.Remove("/footprints/auto/flag_reasons"); });
  }
  Running r(path_);
  httplib::Client client = r.Client();
  const auto res = client.Get(r.Q("/api/session"));
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  const Json all = Json::parse(res->body);
  ASSERT_EQ(all["footprints"].size(), footprints_.size());
  for (std::size_t k = 0; k < footprints_.size(); ++k) {
    const std::size_t s = footprints_[k];
    EXPECT_EQ(all["footprints"][k]["flag_reasons"], "") << "stroke " << s;
    const auto one = client.Get(r.Q("/api/footprints/" + std::to_string(s)));
    ASSERT_TRUE(one);
    ASSERT_EQ(one->status, 200);
    const Json footprint = Json::parse(one->body);
    EXPECT_EQ(footprint["flag_reasons"], "") << "stroke " << s;
    EXPECT_EQ(footprint["flags"].size(), static_cast<std::size_t>(std::popcount(automatic_.flags[s])));
  }
}

TEST_F(ReviewServerTest, TheModelsPredictionIsShownAtTheStrokesPressureAndInclination) {
  // A bilinear model, f = a00 + a01 s_theta + a10 s_d + a11 s_d s_theta for
  // coordinate r with a_ij = r + 1, 0.1 (r + 1), -0.2, 0.05 in the basis
  // order i * 2 + j, over d in [2, 14] mm and theta in [5, 45] deg.
  std::vector<double> coefficients;
  for (int r = 0; r < 16; ++r) {
    for (const double a : {r + 1.0, 0.1 * (r + 1), -0.2, 0.05}) coefficients.push_back(a);
  }
  const FootprintModel model(1, 1, {2, 14}, {5, 45}, coefficients);
  FitSummary summary;
  summary.order_d = summary.order_theta = 1;
  summary.num_terms = summary.rank = 4;
  summary.rms_mm.assign(16, 0.0);
  summary.sigma_mm.assign(16, 0.0);
  const std::string model_path = dir_.File("model.h5");
  WriteModelFile(model_path, MakeModelFileData(model, summary));
  ReviewSessionOptions options;
  options.model_path = model_path;
  ReviewSession session(path_, options);
  const Plan plan = ReadPlan(OpenSessionFile(path_));
  for (std::size_t s : footprints_) {
    const Json footprint = Json::parse(session.FootprintJson(static_cast<int>(s)));
    const double sd = 2 * (plan.strokes[s].pressure_mm - 2) / 12 - 1;
    const double st = 2 * (plan.strokes[s].inclination_deg - 5) / 40 - 1;
    ASSERT_EQ(footprint["prediction"].size(), 8u);
    for (int r = 0; r < 16; ++r) {
      const double expected = (r + 1.0) + 0.1 * (r + 1) * st - 0.2 * sd + 0.05 * sd * st;
      EXPECT_NEAR(footprint["prediction"][r / 2][r % 2].get<double>(), expected, 1e-12) << s << " " << r;
    }
  }
  EXPECT_EQ(Json::parse(session.SessionJson())["model"], "model.h5");
}

TEST_F(ReviewServerTest, AModelsOutliersAreSentBackToReview) {
  // As `brushlab fit --robust cauchy --flag-outliers` leaves them.
  {
    SessionWriter writer(path_);
    writer.Commit([&](h5::File& file) {
      ReviewRequest request;
      request.stroke = stroke_;
      request.reason = "model_outlier";
      request.requested_by = "a-model-id";
      request.rms_residual_mm = 1.5;
      request.standardized = 9.0;
      AppendReviewRequests(file, {request});
    });
  }
  ReviewSession session(path_);
  const Json footprint = Json::parse(session.FootprintJson(stroke_));
  const auto& flags = footprint["flags"];
  EXPECT_NE(std::find(flags.begin(), flags.end(), "model_outlier"), flags.end()) << footprint.dump();
  // The others are not.
  for (std::size_t s : footprints_) {
    if (static_cast<int>(s) == stroke_) continue;
    const Json other = Json::parse(session.FootprintJson(static_cast<int>(s)));
    EXPECT_EQ(std::find(other["flags"].begin(), other["flags"].end(), "model_outlier"), other["flags"].end());
  }
}

// The review is of the grid's footprints: the plan's registration marks
// are counted apart, not listed, and cannot be opened or edited.
TEST_F(ReviewServerTest, RegistrationMarksAreNoFootprintsToReview) {
  Running r(path_);
  httplib::Client client = r.Client();
  auto res = client.Get(r.Q("/api/session"));
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  const Json all = Json::parse(res->body);
  EXPECT_EQ(all["strokes"], automatic_.size());
  EXPECT_EQ(all["registration_marks"], marks_.size());
  std::vector<std::size_t> listed;
  for (const Json& f : all["footprints"]) listed.push_back(f["stroke"].get<std::size_t>());
  std::sort(listed.begin(), listed.end());
  EXPECT_EQ(listed, footprints_);
  int counted = 0;
  for (const auto& [status, count] : all["counts"].items()) counted += count.get<int>();
  EXPECT_EQ(counted, static_cast<int>(footprints_.size()));
  const std::string mark = "/api/footprints/" + std::to_string(marks_.front());
  res = client.Get(r.Q(mark));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
  EXPECT_NE(res->body.find("registration mark"), std::string::npos) << res->body;
  res = client.Post(r.Q(mark), Json{{"revision", 0}, {"action", "reject"}}.dump(), "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
  EXPECT_TRUE(Log().empty());
}

}  // namespace
}  // namespace brushlab
