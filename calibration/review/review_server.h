#pragma once

// The local web server of `brushlab review`: serves the review page (the
// plain HTML/JS/CSS files of calibration/review/web) and the JSON API over
// a ReviewSession.
//
// Security: bound to loopback unless told otherwise; a request whose Host
// header is not the bound address and port is refused (DNS rebinding); every
// request carries the random token of the printed URL (as `?token=`, or the
// cookie that the printed URL sets for the page's own random path
// /s/<hex>/, where it then redirects: other servers of this machine never
// receive the cookie); an edit (any method but GET and HEAD) must be
// application/json and come from the page's own origin (Origin,
// Sec-Fetch-Site); only the files of the web folder are served, by exact
// name. A request's head and body are read within request_timeout_s and
// max_head_bytes + max_body_bytes; a body must declare its length; a
// refused request is answered before its body is read and its connection
// closed.

#include <cstddef>
#include <memory>
#include <string>

#include "calibration/review/review_session.h"

namespace brushlab {

struct ReviewServerOptions {
  // Address to listen on: loopback by default.
  std::string bind_address = "127.0.0.1";
  // Port; 0 takes any free one (see ReviewServer::port()).
  int port = 8765;
  // Folder holding index.html, review.js, review.css; empty = FindReviewWebRoot.
  std::string web_root;
  // The secret of the URL; empty = 32 random hex digits.
  std::string token;
  // Largest request body, bytes.
  std::size_t max_body_bytes = 64 * 1024;
  // Largest request line and headers, bytes (a browser's are below 4 KiB).
  std::size_t max_head_bytes = 16 * 1024;
  // Time to receive one whole request from its first byte, s: a slow client
  // holds a worker at most this long.
  double request_timeout_s = 5.0;
  // Time for the client to take each part of an answer, s.
  double write_timeout_s = 10.0;
  // Connections served at once (the others wait): a browser holds up to six
  // per tab, each slow or hostile client one.
  int worker_threads = 64;

  void Check() const;
};

// The page's folder: $BRUSHLAB_REVIEW_WEB if set, else
// <folder of the program>/../share/brushlab/review, else the source tree's
// calibration/review/web. Throws brushlab::Error naming where it looked.
std::string FindReviewWebRoot();

class ReviewServer {
 public:
  // Binds the socket (so the port is known and a port in use is an error
  // here, naming the address); does not serve until Run.
  ReviewServer(ReviewSession& session, const ReviewServerOptions& options);
  ~ReviewServer();
  ReviewServer(const ReviewServer&) = delete;
  ReviewServer& operator=(const ReviewServer&) = delete;

  int port() const;
  const std::string& token() const;
  // http://ADDRESS:PORT/?token=TOKEN
  std::string Url() const;
  // Serves until Stop (from another thread).
  void Run();
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brushlab
