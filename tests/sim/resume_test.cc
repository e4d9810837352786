// Resumable output folders (sim/resume.h, issue 24): a killed run's staging is adopted by the same
// command with its verified cases, cleaned otherwise; another command's --out is refused unless
// --overwrite, which replaces it whole; a run that cannot fit on the disk is refused.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "sim/error.h"
#include "sim/files.h"
#include "sim/resume.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;

class Resume : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("preflight_resume_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    out_ = root_ / "out";
  }
  void TearDown() override { fs::remove_all(root_); }

  // What a kill leaves: the staging folder as it is, under the name of a process that is gone
  // (PIDs above the kernel's pid_max are never running).
  fs::path Kill(ResumableDir& d) {
    const fs::path dead = root_ / ".out.staging-999999999-1";
    fs::copy(d.dir().staging(), dead, fs::copy_options::recursive);
    return dead;
  }
  static void WriteCase(ResumableDir& d, const std::string& key, const std::string& text) {
    d.dir().Write(key + ".txt", text);
    d.FinishCase(key, {{key + ".txt", ""}}, "payload of " + key);
  }
  std::vector<std::string> Beside() const {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(root_)) v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
  }

  fs::path root_, out_;
  const CommandIdentity a_{"sweep", R"({"file":"a.yaml","count":3})"};
  const CommandIdentity b_{"sweep", R"({"file":"a.yaml","count":4})"};
};

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

TEST_F(Resume, AKilledRunIsAdoptedWithItsVerifiedCasesOnly) {
  {
    ResumableDir d(out_, a_, false);
    WriteCase(d, "case-0", "zero");
    WriteCase(d, "case-1", "one");
    WriteCase(d, "case-2", "two");
    d.dir().Write("case-3.txt", "half");  // written, never finished
    const fs::path dead = Kill(d);
    // The kill came after case-2's file was damaged (e.g. by hand): that case is run again.
    WriteFileAtomic(dead / "case-2.txt", "tampered");
  }
  ResumableDir again(out_, a_, false);
  ASSERT_EQ(again.finished().size(), 2u);
  EXPECT_EQ(again.finished().at("case-0"), "payload of case-0");
  EXPECT_EQ(again.finished().at("case-1"), "payload of case-1");
  EXPECT_EQ(again.finished_bytes(), 7u);  // "zero" + "one"
  const fs::path s = again.dir().staging();
  EXPECT_TRUE(fs::exists(s / "case-0.txt"));
  EXPECT_FALSE(fs::exists(s / "case-2.txt")) << "a case whose file does not match its hash is not kept";
  EXPECT_FALSE(fs::exists(s / "case-3.txt")) << "a case cut short is not kept";
  EXPECT_FALSE(fs::exists(root_ / ".out.staging-999999999-1")) << "the dead staging was taken over";
  WriteCase(again, "case-2", "two");
  again.Commit();
  EXPECT_EQ(ReadFile(out_ / "case-0.txt"), "zero");
  EXPECT_EQ(ReadFile(out_ / "case-2.txt"), "two");
  EXPECT_FALSE(fs::exists(out_ / ".journal")) << "the journal is not part of the output";
  EXPECT_TRUE(fs::exists(out_ / "command.json"));
  EXPECT_EQ(Beside(), std::vector<std::string>{"out"}) << "no staging left beside the output";
}

// A kill inside Commit (between moving the old output aside and deleting it) leaves
// `.out.old-PID-N`: the next run on that output removes it.
TEST_F(Resume, AReplacementKilledHalfWayIsCleanedUp) {
  fs::create_directories(root_ / ".out.old-999999999-3" / "scans");
  WriteFileAtomic(root_ / ".out.old-999999999-3" / "scans" / "x", "old");
  ResumableDir d(out_, a_, false);
  WriteCase(d, "case-0", "zero");
  d.Commit();
  EXPECT_EQ(Beside(), std::vector<std::string>{"out"});
}

TEST_F(Resume, AnotherCommandsStagingIsRemovedNotAdopted) {
  {
    ResumableDir d(out_, a_, false);
    WriteCase(d, "case-0", "zero");
    Kill(d);
  }
  ResumableDir other(out_, b_, false);
  EXPECT_TRUE(other.finished().empty());
  EXPECT_FALSE(fs::exists(root_ / ".out.staging-999999999-1")) << "stale staging of a dead process is cleaned";
}

TEST_F(Resume, ADamagedOrCutJournalRecordIsNotTrusted) {
  fs::path dead;
  {
    ResumableDir d(out_, a_, false);
    WriteCase(d, "case-0", "zero");
    dead = Kill(d);
  }
  fs::path entry;
  for (const auto& e : fs::directory_iterator(dead / ".journal")) entry = e.path();
  ASSERT_FALSE(entry.empty());
  std::string j = ReadFile(entry);
  j[j.find("payload")] = 'P';
  WriteFileAtomic(entry, j);
  ResumableDir again(out_, a_, false);
  EXPECT_TRUE(again.finished().empty());
}

TEST_F(Resume, AKillInTheMiddleOfAJournalRecordLosesOnlyThatCase) {
  fs::path dead;
  {
    ResumableDir d(out_, a_, false);
    WriteCase(d, "case-0", "zero");
    WriteCase(d, "case-1", "one");
    dead = Kill(d);
  }
  fs::path log;
  for (const auto& e : fs::directory_iterator(dead / ".journal")) log = e.path();
  const std::string j = ReadFile(log);
  WriteFileAtomic(log, j.substr(0, j.size() - 5));  // the last record cut short
  ResumableDir again(out_, a_, false);
  ASSERT_EQ(again.finished().size(), 1u);
  EXPECT_TRUE(again.finished().count("case-0"));
  EXPECT_FALSE(fs::exists(again.dir().staging() / "case-1.txt"));
}

TEST_F(Resume, AnotherCommandsOutputIsRefusedUnlessOverwrite) {
  {
    ResumableDir d(out_, a_, false);
    WriteCase(d, "case-0", "zero");
    d.Commit();
  }
  const std::string e = ErrorOf([&] { ResumableDir d(out_, b_, false); });
  EXPECT_NE(e.find("'" + out_.string() + "' was written by a different command"), std::string::npos) << e;
  EXPECT_NE(e.find("--overwrite"), std::string::npos) << e;
  EXPECT_EQ(Beside(), std::vector<std::string>{"out"}) << "a refusal touches nothing";
  {
    ResumableDir d(out_, b_, true);
    WriteCase(d, "case-9", "nine");
    d.Commit();
  }
  EXPECT_FALSE(fs::exists(out_ / "case-0.txt")) << "--overwrite replaces the folder whole, it does not merge";
  EXPECT_EQ(ReadFile(out_ / "case-9.txt"), "nine");
  // The same command on its own finished output runs again (no refusal).
  EXPECT_EQ(ErrorOf([&] { ResumableDir d(out_, b_, false); }), "no error");
}

TEST_F(Resume, AFolderNotWrittenByTheCommandIsRefused) {
  fs::create_directories(out_);
  WriteFileAtomic(out_ / "notes.txt", "mine");
  const std::string e = ErrorOf([&] { ResumableDir d(out_, a_, false); });
  EXPECT_NE(e.find("is not empty and was not written by preflight sweep"), std::string::npos) << e;
  EXPECT_EQ(ReadFile(out_ / "notes.txt"), "mine");
  WriteFileAtomic(root_ / "file", "x");
  EXPECT_NE(ErrorOf([&] { ResumableDir d(root_ / "file", a_, true); }).find("exists and is not a folder"),
            std::string::npos);
}

TEST_F(Resume, AnotherLiveRunOnTheSameOutputIsRefused) {
  ResumableDir d(out_, a_, false);  // this process is alive
  const std::string e = ErrorOf([&] { ResumableDir twice(out_, a_, false); });
  EXPECT_NE(e.find("is being written by another preflight (pid " + std::to_string(::getpid())), std::string::npos) << e;
}

TEST_F(Resume, IdentityDependsOnTheCommandAndItsInputs) {
  EXPECT_NE(a_.Hash(), b_.Hash());
  EXPECT_NE(a_.Hash(), (CommandIdentity{"sample", a_.inputs}).Hash());
  EXPECT_EQ(a_.Hash(), (CommandIdentity{"sweep", a_.inputs}).Hash());
}

TEST(Progress, ARunThatCannotFitOnTheDiskIsRefusedAfterTheFirstCase) {
  ProgressMeter p("sweep", 1000, 0, "/tmp/x", false);
  std::vector<std::string> lines;
  p.set_print([&](const std::string& l) { lines.push_back(l); });
  p.set_free_bytes([] { return uint64_t{5000000}; });  // 5 MB free
  const std::string e = ErrorOf([&] { p.Done(1000000); });  // 1 MB per case, 999 left
  EXPECT_NE(e.find("the 999 cases left need about 999.0 MB (1.0 MB per case)"), std::string::npos) << e;
  EXPECT_NE(e.find("5.0 MB free"), std::string::npos) << e;
  EXPECT_NE(e.find("--force"), std::string::npos) << e;
  try {
    ProgressMeter q("sweep", 1000, 0, "/tmp/x", false);
    q.set_print([](const std::string&) {});
    q.set_free_bytes([] { return uint64_t{5000000}; });
    q.Done(1000000);
    ADD_FAILURE() << "not refused";
  } catch (const RuntimeFailure&) {
    // exit 3: the environment cannot hold the run
  }
}

TEST(Progress, ForceRunsAnywayAndCountsOnlyTheCasesLeft) {
  std::vector<std::string> lines;
  ProgressMeter p("sample", 10, 4, "/tmp/x", true);
  p.set_print([&](const std::string& l) { lines.push_back(l); });
  p.set_free_bytes([] { return uint64_t{0}; });
  EXPECT_EQ(ErrorOf([&] { p.Done(100); }), "no error");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("the 5 cases left need about 500 B"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("running anyway (--force)"), std::string::npos) << lines[0];
}

TEST(Progress, HumanUnits) {
  EXPECT_EQ(HumanBytes(999), "999 B");
  EXPECT_EQ(HumanBytes(1.2e12), "1.2 TB");
  EXPECT_EQ(HumanSeconds(4.25), "4.2 s");
  EXPECT_EQ(HumanSeconds(200), "3 min 20 s");
  EXPECT_EQ(HumanSeconds(7500), "2 h 05 min");
}

}  // namespace
}  // namespace preflight
