#include "kestrel/core/latlon.hpp"

#include <gtest/gtest.h>

namespace kestrel::core {

TEST(LatLon, ParsesTwoNumbersWithOptionalSpaces) {
  auto p = parse_latlon("58.395, 15.578");
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->lat_deg, 58.395);
  EXPECT_DOUBLE_EQ(p->lon_deg, 15.578);
  EXPECT_TRUE(parse_latlon("-90,180"));
  EXPECT_TRUE(parse_latlon("+1,-2"));
}

TEST(LatLon, RefusesWhatIsNotAPosition) {
  for (const char* bad : {"", "58.3", "58.3,", ",15", "a,b", "58.3,15.5,3", "91,0", "0,181", "nan,0",
                          "inf,0", "1e400,0", "58.3 15.5", "58.3,15.5x"})
    EXPECT_FALSE(parse_latlon(bad)) << bad;
}

TEST(Number, TheWholeTextMustBeAFiniteNumber) {
  EXPECT_EQ(parse_number(" 2.5 "), 2.5);
  EXPECT_FALSE(parse_number("2.5m"));
  EXPECT_FALSE(parse_number("nan"));
  EXPECT_FALSE(parse_number(""));
}

}  // namespace kestrel::core
