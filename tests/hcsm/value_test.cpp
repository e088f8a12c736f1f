// Value: construction, conversion, truthiness and JSON round trips.
#include <gtest/gtest.h>

#include "kestrel/hcsm/value.hpp"

using kestrel::hcsm::Value;

TEST(HcsmValue, HoldsEachTypeAndConvertsIntToDouble) {
  EXPECT_TRUE(Value().is_null());
  EXPECT_TRUE(Value(true).as_bool());
  EXPECT_EQ(Value(int64_t{7}).as_int(), 7);
  EXPECT_DOUBLE_EQ(Value(7).as_double(), 7.0);
  EXPECT_DOUBLE_EQ(Value(2.5).as_double(), 2.5);
  EXPECT_EQ(Value("abc").as_string(), "abc");
  Value v = Value::vector({1, 2, 3});
  ASSERT_TRUE(v.is_vector());
  EXPECT_EQ(v.as_vector().n, 3);
  EXPECT_THROW((void)Value(1.5).as_int(), std::bad_variant_access);
}

TEST(HcsmValue, TruthinessFollowsEcmascript) {
  EXPECT_FALSE(Value().truthy());
  EXPECT_FALSE(Value(0).truthy());
  EXPECT_FALSE(Value("").truthy());
  EXPECT_TRUE(Value("0").truthy());
  EXPECT_TRUE(Value(0.1).truthy());
}

TEST(HcsmValue, JsonRoundTripKeepsOrderAndTypes) {
  Value v = Value::from_json(R"({"b":1,"a":[true,null,2.5,"x"]})");
  ASSERT_TRUE(v.is_map());
  EXPECT_EQ(v.as_map()[0].first, "b");
  EXPECT_EQ(v.to_json(), R"({"b":1,"a":[true,null,2.5,"x"]})");
  EXPECT_EQ(Value::vector({1, 0.5}).to_json(), "[1,0.5]");
  EXPECT_EQ(Value("q\"\n").to_json(), R"("q\"\n")");
  EXPECT_THROW(Value::from_json("{bad"), std::invalid_argument);
}
