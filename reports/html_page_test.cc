#include "reports/html_page.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "datasets/error.h"

namespace brushlab::html {
namespace {

using ::testing::HasSubstr;

std::vector<std::uint8_t> Bytes(const std::string& text) { return {text.begin(), text.end()}; }

TEST(HtmlPage, DataUriIsBase64AsRfc4648Has) {
  // RFC 4648 section 10's test vectors.
  EXPECT_EQ(DataUri("text/plain", Bytes("")), "data:text/plain;base64,");
  EXPECT_EQ(DataUri("text/plain", Bytes("f")), "data:text/plain;base64,Zg==");
  EXPECT_EQ(DataUri("text/plain", Bytes("fo")), "data:text/plain;base64,Zm8=");
  EXPECT_EQ(DataUri("text/plain", Bytes("foo")), "data:text/plain;base64,Zm9v");
  EXPECT_EQ(DataUri("text/plain", Bytes("foob")), "data:text/plain;base64,Zm9vYg==");
  EXPECT_EQ(DataUri("text/plain", Bytes("fooba")), "data:text/plain;base64,Zm9vYmE=");
  EXPECT_EQ(DataUri("text/plain", Bytes("foobar")), "data:text/plain;base64,Zm9vYmFy");
  EXPECT_EQ(DataUri("image/png", {0xff, 0xfe, 0x00}), "data:image/png;base64,//4A");
}

TEST(HtmlPage, PageAndCells) {
  const std::string page = PageStart("a <b> & c", ".x{color:red}") + PageEnd();
  EXPECT_THAT(page, HasSubstr("<title>a &lt;b&gt; &amp; c</title>"));
  EXPECT_THAT(page, HasSubstr(".x{color:red}</style>"));
  EXPECT_THAT(page, HasSubstr("</body>\n</html>\n"));
  EXPECT_EQ(NumberCell(0.1, 2, "rms"), "<td class=\"num\" id=\"rms\" data-value=\"0.10000000000000001\">0.10</td>");
  EXPECT_EQ(NumberCell(std::nan(""), 3), "<td class=\"num\" data-value=\"nan\">nan</td>");
}

TEST(HtmlPage, PrintingWithoutABrowserIsAClearError) {
  try {
    PrintHtmlToPdf("page.html", "page.pdf", "/nonexistent/chromium");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("/nonexistent/chromium"));
  }
}

}  // namespace
}  // namespace brushlab::html
