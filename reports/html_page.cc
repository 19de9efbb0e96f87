#include "reports/html_page.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "datasets/error.h"
#include "reports/svg_plot.h"

extern char** environ;

namespace brushlab::html {

std::string PageStart(const std::string& title, const std::string& extra_css) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<title>" << svg::Escape(title) << "</title>\n<style>\n"
    << "body{font-family:sans-serif;margin:2em auto;max-width:1200px;color:#222;line-height:1.4}\n"
    << "h1{font-size:1.5em}h2{font-size:1.2em;border-bottom:1px solid #ccc;margin-top:2em}\n"
    << "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;padding:2px 8px}"
    << "th{background:#f0f0f0}td.num{text-align:right;font-variant-numeric:tabular-nums}\n"
    << ".figures{display:flex;flex-wrap:wrap;gap:8px}.warn{color:#a40}\n"
    << "svg{max-width:100%;height:auto}\n"
    << "@media print{body{margin:0;max-width:none}h2{break-before:auto}"
       ".figures,table,svg{break-inside:avoid}}\n"
    << extra_css << "</style>\n</head>\n<body>\n";
  return h.str();
}

std::string PageEnd() { return "</body>\n</html>\n"; }

std::string NumberCell(double value, int precision, const std::string& id) {
  return "<td class=\"num\"" + (id.empty() ? std::string() : " id=\"" + id + "\"") +
         " data-value=\"" + svg::Exact(value) + "\">" + svg::Number(value, precision) + "</td>";
}

std::string DataUri(const std::string& mime_type, const std::vector<std::uint8_t>& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out = "data:" + mime_type + ";base64,";
  out.reserve(out.size() + (bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) | bytes[i + 2];
    for (int shift : {18, 12, 6, 0}) out += kAlphabet[(v >> shift) & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (two ? std::uint32_t{bytes[i + 1]} << 8 : 0u);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace brushlab::html

namespace brushlab {
namespace {

namespace fs = std::filesystem;

std::string FindChromium(const std::string& requested) {
  if (!requested.empty()) return requested;
  if (const char* env = std::getenv("BRUSHLAB_CHROMIUM"); env != nullptr && *env) return env;
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "");
  std::vector<std::string> folders;
  for (std::string dir; std::getline(dirs, dir, ':');) folders.push_back(dir.empty() ? "." : dir);
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    for (const std::string& dir : folders) {
      const fs::path candidate = fs::path(dir) / name;
      if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    }
  }
  throw Error("no Chromium found to print the PDF (install Debian's chromium, or set "
              "BRUSHLAB_CHROMIUM)");
}

}  // namespace

void PrintHtmlToPdf(const std::string& html_path, const std::string& pdf_path,
                    const std::string& chromium) {
  const std::string browser = FindChromium(chromium);
  const std::string temporary = pdf_path + ".partial.pdf";
  std::error_code error;
  fs::remove(temporary, error);
  const fs::path profile = fs::temp_directory_path() / ("brushlab-chromium-" + std::to_string(::getpid()));
  fs::create_directories(profile, error);
  std::vector<std::string> args = {browser,
                                   "--headless",
                                   "--disable-gpu",
                                   "--no-first-run",
                                   "--no-default-browser-check",
                                   "--user-data-dir=" + profile.string(),
                                   "--no-pdf-header-footer",
                                   "--print-to-pdf=" + temporary,
                                   "file://" + fs::absolute(html_path).string()};
  // Chromium refuses to run as root inside its sandbox.
  if (::geteuid() == 0) args.insert(args.begin() + 1, "--no-sandbox");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, browser.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    fs::remove_all(profile, error);
    throw Error(browser + ": cannot run it to print the PDF: " + std::strerror(spawned));
  }
  // A browser that hangs must not hang the report: 120 s is ample for one page.
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      fs::remove_all(profile, error);
      fs::remove(temporary, error);
      throw Error(browser + ": still printing the PDF after 120 s; stopped it");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  fs::remove_all(profile, error);
  std::ifstream pdf(temporary, std::ios::binary);
  char magic[5] = {};
  pdf.read(magic, 5);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || std::string(magic, 5) != "%PDF-") {
    fs::remove(temporary, error);
    throw Error(browser + ": printing " + html_path + " to PDF failed");
  }
  fs::rename(temporary, pdf_path, error);
  if (error) throw Error(pdf_path + ": cannot write: " + error.message());
}

}  // namespace brushlab
