#include "kestrel/core/input_error.hpp"

#include <gtest/gtest.h>

namespace kestrel::core {

TEST(InputError, MessageNamesFileLineColumnAndWhatWasExpected) {
  InputError e("tracks.csv", 12, 3, "expected a number for column 't'");
  EXPECT_STREQ(e.what(), "tracks.csv:12:3: expected a number for column 't'");
  EXPECT_EQ(e.source, "tracks.csv");
  EXPECT_EQ(e.line, 12);
  EXPECT_EQ(e.column, 3);
  EXPECT_EQ(e.expected, "expected a number for column 't'");
}

TEST(InputError, PositionsThatDoNotApplyAreLeftOut) {
  EXPECT_STREQ(InputError("plan.plan", 4, 0, "x").what(), "plan.plan:4: x");
  EXPECT_STREQ(InputError("--home", "expected LAT,LON").what(), "--home: expected LAT,LON");
  EXPECT_STREQ(InputError("", "x").what(), "<input>: x");
}

}  // namespace kestrel::core
