#pragma once

// What every report page shares: one self-contained HTML file (no script,
// nothing from the network: figures are inline SVG, images data: URIs), its
// head and style, number cells that carry their exact value for tests and
// tools, and printing the page to PDF with a headless Chromium.

#include <cstdint>
#include <string>
#include <vector>

namespace brushlab::html {

// "<!DOCTYPE html>...<body>\n": the title (escaped), the reports' shared
// style, then `extra_css` verbatim.
std::string PageStart(const std::string& title, const std::string& extra_css = "");
// "</body></html>".
std::string PageEnd();

// A right-aligned table cell showing `value` to `precision` decimals, with
// all its digits in data-value and an optional id.
std::string NumberCell(double value, int precision, const std::string& id = "");

// A data: URI of `bytes` (base64, RFC 4648), e.g. for an <image> in a figure.
std::string DataUri(const std::string& mime_type, const std::vector<std::uint8_t>& bytes);

}  // namespace brushlab::html

namespace brushlab {

// Prints `html_path` to `pdf_path` with a headless Chromium: `chromium`, or
// when empty $BRUSHLAB_CHROMIUM, else `chromium`, `chromium-browser` or
// `google-chrome` on PATH. Throws brushlab::Error when no Chromium is found
// or it fails. The PDF appears complete or not at all.
void PrintHtmlToPdf(const std::string& html_path, const std::string& pdf_path,
                    const std::string& chromium = "");

}  // namespace brushlab
