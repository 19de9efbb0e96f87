// review: the browser review and correction tool over a session.

#include <pthread.h>
#include <signal.h>

#include <iostream>
#include <memory>
#include <thread>

#include "calibration/review/review_server.h"
#include "calibration/review/review_session.h"
#include "cli/commands.h"
#include "datasets/error.h"

namespace brushlab::cli {
namespace {

struct ReviewArgs {
  std::string session;
  ReviewSessionOptions session_options;
  ReviewServerOptions server_options;
};

void RunReview(const ReviewArgs& args) {
  // Ctrl-C and SIGTERM are taken by one thread (sigwait) that stops the
  // server; every other thread (the server's, OpenCV's) has them blocked,
  // so they are blocked before any thread starts.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  struct Unblock {
    sigset_t* set;
    ~Unblock() { pthread_sigmask(SIG_UNBLOCK, set, nullptr); }
  } unblock{&stop_signals};
  ReviewSession session(args.session, args.session_options);
  ReviewServer server(session, args.server_options);
  std::thread waiter([&] {
    int signal_number = 0;
    sigwait(&stop_signals, &signal_number);
    server.Stop();
  });
  std::cout << "brushlab review: " << args.session << " at " << server.Url() << "\n"
            << "Open that address in a browser on this machine; Ctrl-C stops." << std::endl;
  server.Run();
  pthread_kill(waiter.native_handle(), SIGTERM);
  waiter.join();
  // Every change is already saved (in the journal); this folds the last
  // ones into the file itself. A failure is an error line and exit code 1,
  // and the changes stay in the journal for the next brushlab command.
  session.FoldJournal();
  std::cout << "brushlab review: stopped; every change is saved in " << args.session << std::endl;
}

}  // namespace

void RegisterReviewCommand(CLI::App& app) {
  auto args = std::make_shared<ReviewArgs>();
  CLI::App* review = app.add_subcommand(
      "review", "Review and correct the footprints of a session in a browser (a local web page).");
  review->add_option("SESSION", args->session, "The calibrated session file.")->required();
  review->add_option("--port", args->server_options.port, "Port to listen on (0 = any free port).")
      ->capture_default_str();
  review->add_option("--bind", args->server_options.bind_address,
                     "Address to listen on; anything but loopback lets other machines in.")
      ->capture_default_str();
  review->add_option("--model", args->session_options.model_path,
                     "A model file: its prediction at each stroke's (d, theta) is drawn too.");
  review->add_flag("--accept-changed", args->session_options.accept_changed_content,
                   "Open a session whose data no longer match its content hash (changed outside "
                   "brushlab) as it is, instead of refusing it; recorded in the file.");
  review->add_option("--operator", args->session_options.operator_name,
                     "Who reviews (recorded with every correction).")
      ->capture_default_str();
  review->footer(
      "Prints the page's address (with its secret token) and serves until Ctrl-C. Every\n"
      "change goes to the session's correction log, as `brushlab correct` does: it is\n"
      "saved at once in the journal .SESSION.journal beside the file (synced to disk\n"
      "before the page hears back) and folded into the file when edits pause and at\n"
      "Ctrl-C. Readers that only read the file (dataset info, h5py) see a change once\n"
      "it is folded in; after a crash or kill -9 the next brushlab command that opens\n"
      "the session (or the next review) folds the journal in first.\n"
      "Keys on the page: D / A next / previous, Enter accept, R reject, F flag,\n"
      "Ctrl+Z / Ctrl+Y undo / redo, Ctrl+F fit, arrows nudge the selected vertex.\n"
      "Examples:\n"
      "  brushlab review s.h5\n"
      "  brushlab review s.h5 --port 0 --model model.h5 --operator Lam");
  review->callback([args] { RunReview(*args); });
}

}  // namespace brushlab::cli
