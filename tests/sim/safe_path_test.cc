// SafePathComponent: an id never climbs out of an output folder (issue 24).
#include <gtest/gtest.h>

#include "sim/error.h"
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

namespace preflight {
namespace {

TEST(StagedDir, RefusesTheFilesystemRoot) {
  for (const char* root : {"/", "///", "/tmp/.."}) {
    try {
      StagedDir d(root);
      ADD_FAILURE() << root << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("filesystem root"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace preflight
