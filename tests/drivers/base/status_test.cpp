#include "drivers/base/status.h"

#include <gtest/gtest.h>

namespace omninav {
namespace {

Result<int> Half(int x) {
  if (x % 2) return Status::Invalid("odd value " + std::to_string(x));
  return x / 2;
}

TEST(StatusTest, ErrnoCarriesContext) {
  Status s = Status::FromErrno(-ENODEV, "open /dev/video0");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), ENODEV);
  EXPECT_NE(s.message().find("open /dev/video0"), std::string::npos);
  EXPECT_TRUE(Status::Ok().ok());
}

TEST(ResultTest, ValueOrError) {
  auto a = Half(4);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(*a, 2);
  auto b = Half(3);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), EINVAL);
  EXPECT_NE(b.status().message().find("odd value 3"), std::string::npos);
}

}  // namespace
}  // namespace omninav
