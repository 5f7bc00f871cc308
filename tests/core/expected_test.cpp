#include "softshape/core/expected.hpp"

#include <gtest/gtest.h>

namespace softshape {
namespace {

Expected<double> parsePositive(double x) {
  if (x > 0) return x;
  return Error{"value " + std::to_string(x) + " must be > 0"};
}

TEST(Expected, HoldsValueOrError) {
  const auto good = parsePositive(2.0);
  ASSERT_TRUE(good.hasValue());
  EXPECT_DOUBLE_EQ(*good, 2.0);
  const auto bad = parsePositive(-1.0);
  ASSERT_FALSE(bad.hasValue());
  EXPECT_NE(bad.error().message.find("must be > 0"), std::string::npos);
  EXPECT_THROW((void)bad.value(), SetupError);
}

TEST(Status, DefaultIsOkAndErrorCarriesMessage) {
  EXPECT_TRUE(Status::ok().isOk());
  const Status s = Error{"port /dev/ttyUSB0 missing"};
  EXPECT_FALSE(s.isOk());
  EXPECT_EQ(s.message(), "port /dev/ttyUSB0 missing");
}

}  // namespace
}  // namespace softshape
