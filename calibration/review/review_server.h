#pragma once

// The local web server of `brushlab review`: serves the review page (the
// plain HTML/JS/CSS files of calibration/review/web) and the JSON API over
// a ReviewSession.
//
// Security: bound to loopback unless told otherwise; a request whose Host
// header is not the bound address and port is refused (DNS rebinding); every
// request carries the random token of the printed URL (as `?token=`, or the
// cookie the first page load sets); only the files of the web folder are
// served, by exact name; request bodies are limited in size.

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
