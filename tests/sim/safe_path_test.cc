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

// Issue 24: an output folder may be replaced whole (--overwrite), so it is never a folder that
// holds more than the run: a top-level folder, the home folder, the current folder or a parent.
TEST(StagedDir, RefusesFoldersThatHoldMoreThanTheRun) {
  const std::string cwd = std::filesystem::current_path().string();
  const std::string parent = std::filesystem::current_path().parent_path().string();
  for (const std::string& bad : {std::string("/tmp"), std::string("/usr/"), std::string("/home"), cwd, parent,
                                 std::string("."), std::string(".."), std::string("../")}) {
    try {
      StagedDir::NormalizedOut(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("(valid: a folder of its own"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(StagedDir::NormalizedOut("/tmp/run/").string(), "/tmp/run");
  EXPECT_EQ(StagedDir::NormalizedOut("out/run").string(), "out/run");
  if (const char* home = std::getenv("HOME"); home && std::string(home).size() > 1) {
    try {
      StagedDir::NormalizedOut(home);
      ADD_FAILURE() << "HOME accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("the home folder"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace preflight
