// printable() (printable.hpp): what a terminal would act on becomes an escape, the rest stays.
#include <gtest/gtest.h>

#include <string>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/printable.hpp"

namespace {

using proprio::codegen::printable;

TEST(Printable, ControlCharactersBecomeEscapes) {
  EXPECT_EQ(printable("a\nb\tc\rd"), "a\\nb\\tc\\rd");
  EXPECT_EQ(printable("\x1b[2J\x1b]0;title\x07"), "\\x1b[2J\\x1b]0;title\\x07");
  EXPECT_EQ(printable(std::string("nul\0del\x7f", 8)), "nul\\x00del\\x7f");
}

TEST(Printable, PrintableTextAndUtf8StayAsTheyAre) {
  EXPECT_EQ(printable("tiny.yaml: 'material.density' = 1e308 (a \\ b) \"q\""), "tiny.yaml: 'material.density' = 1e308 (a \\ b) \"q\"");
  EXPECT_EQ(printable("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"), "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80");
}

TEST(Printable, C1AndBidirectionalControlsAndBytesThatAreNotUtf8BecomeEscapes) {
  EXPECT_EQ(printable("\xc2\x9b" "31m"), "\\xc2\\x9b31m");          // U+009B, the 8-bit CSI
  EXPECT_EQ(printable("ab\xe2\x80\xae" "cd"), "ab\\xe2\\x80\\xaecd");  // U+202E, right-to-left override
  EXPECT_EQ(printable("\x9b" "31m"), "\\x9b31m");                    // a lone continuation byte
  EXPECT_EQ(printable("\xc3"), "\\xc3");                             // a sequence cut short
  EXPECT_EQ(printable("\xc0\xaf"), "\\xc0\\xaf");                    // an overlong '/'
  EXPECT_EQ(printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");           // a surrogate
}

TEST(Printable, EscapingTwiceChangesNothing) {
  const std::string once = printable("a\x1b[1m\n\xff\\x1b");
  EXPECT_EQ(once, "a\\x1b[1m\\n\\xff\\x1b");
  EXPECT_EQ(printable(once), once);
}

TEST(Printable, EveryOfflineErrorMessageIsPrintable) {
  EXPECT_STREQ(proprio::codegen::Error("robot file 'a\nb\x1b[31m.yaml' not found").what(), "robot file 'a\\nb\\x1b[31m.yaml' not found");
  EXPECT_STREQ(proprio::codegen::RobotFileError("x\ty").what(), "x\\ty");
}

}  // namespace
