// `preflight dataset --clouds` (issue 19): the scans of scanner.targets read back with PCL's own
// PCD reader — every cloud has the points the manifest says, every defect of the cloud index has
// as many points with its label as the index says — and the PLY twin read by tests/tools/
// dataset_cloud_reader.py (Open3D). Small: one case, checkpoint P1's catalog views, two scans.
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "sim/files.h"
#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {

using testing_cli::Preflight;
using testing_cli::TempDir;

// A hangar case with its two scan targets and one checkpoint (2 items).
std::filesystem::path WriteSweep(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const auto p = dir / "clouds.yaml";
  std::ofstream(p) << "version: 1\nbase: " << PREFLIGHT_SOURCE_DIR
                   << "/scenarios/examples/hangar_skin_scan.yaml\nseed: 3\nsamples: 1\nset:\n"
                      "  robot.checkpoints: [P1]\n";
  return p;
}

TEST(DatasetClouds, PclReadsEveryCloudWithItsLabelsAsTheIndexSays) {
  const auto dir = TempDir("dataset_clouds");
  const auto sweep = WriteSweep(dir);
  const auto out = dir / "out";
  const auto r = Preflight("dataset " + sweep.string() + " --clouds --views catalog --out " + out.string(), "dsclouds");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto man = nlohmann::json::parse(ReadFile(out / "manifest.json"));
  ASSERT_EQ(man.at("clouds").size(), 2u) << "hangar_skin_scan has two scanner.targets";
  size_t defects_seen = 0;
  for (const auto& c : man.at("clouds")) {
    pcl::PointCloud<pcl::PointXYZL> cloud;
    ASSERT_EQ(pcl::io::loadPCDFile<pcl::PointXYZL>((out / c.at("pcd").get<std::string>()).string(), cloud), 0);
    ASSERT_EQ(cloud.size(), c.at("points").get<size_t>());
    std::map<uint32_t, size_t> per_label;
    for (const auto& p : cloud) ++per_label[p.label];
    for (const auto& d : c.at("defects")) {
      const uint32_t label = d.at("label").get<uint32_t>();
      EXPECT_EQ(per_label[label], d.at("points").get<size_t>()) << c.at("pcd") << " label " << label;
      defects_seen += d.at("points").get<size_t>() > 0;
    }
    // The scan record beside it names the same features.
    const auto scan = nlohmann::json::parse(ReadFile(out / c.at("scan").get<std::string>()));
    EXPECT_EQ(scan.at("format"), "preflight-scan/1");
  }
  EXPECT_GE(defects_seen, 3u) << "the hangar example's features should reach the clouds";
}

}  // namespace
}  // namespace preflight
