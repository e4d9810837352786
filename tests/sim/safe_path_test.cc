// SafePathComponent: an id never climbs out of an output folder (issue 24).
#include <gtest/gtest.h>

#include "sim/files.h"

namespace preflight {
namespace {

TEST(SafePathComponent, DotsSlashesAndEmptyStayInside) {
  EXPECT_EQ(SafePathComponent(".."), "_..");
  EXPECT_EQ(SafePathComponent("."), "_.");
  EXPECT_EQ(SafePathComponent(""), "_");
  EXPECT_EQ(SafePathComponent("../x"), ".._x");  // the slash is replaced: one component
  EXPECT_EQ(SafePathComponent("a/b\\c d"), "a_b_c_d");
  EXPECT_EQ(SafePathComponent("case-000042"), "case-000042");
  EXPECT_EQ(SafePathComponent("S1.v2"), "S1.v2");
}

}  // namespace
}  // namespace preflight
