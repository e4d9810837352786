// `preflight render` (issue 4, CLI contract): the four outputs with the right sizes and types,
// frame.json parses and carries the item's ground truth, blind pointing with zero pose error puts
// the item on the principal point, two runs give identical bytes, bad arguments are one line,
// exit 2, nothing written. Rendering an A320 frame takes seconds here, so the suite renders three
// frames in total (MSAA off) and shares them between tests.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "assets/a320.h"
#include "scenarios/scenario.h"
#include "scenarios/world.h"
#include "sim/error.h"
#include "sim/files.h"
#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;

using testing_cli::CliRun;
using testing_cli::Lines;

CliRun Preflight(const std::string& args) { return testing_cli::Preflight(args, "render_cli"); }
std::filesystem::path TempDir(const std::string& name) { return testing_cli::TempDir("render_cli_" + name); }


uint32_t Be32(const std::string& s, size_t at) {
  return (uint32_t(uint8_t(s[at])) << 24) | (uint32_t(uint8_t(s[at + 1])) << 16) |
         (uint32_t(uint8_t(s[at + 2])) << 8) | uint32_t(uint8_t(s[at + 3]));
}
uint16_t Le16(const std::string& s, size_t at) { return uint16_t(uint8_t(s[at]) | (uint8_t(s[at + 1]) << 8)); }
uint32_t Le32(const std::string& s, size_t at) { return uint32_t(Le16(s, at)) | (uint32_t(Le16(s, at + 2)) << 16); }

struct PngHeader {
  uint32_t width = 0, height = 0;
  int bit_depth = 0, color_type = -1;
};
PngHeader ReadPngHeader(const std::string& bytes) {
  PngHeader h;
  if (bytes.size() < 33 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 || bytes.compare(12, 4, "IHDR") != 0) return h;
  h.width = Be32(bytes, 16);
  h.height = Be32(bytes, 20);
  h.bit_depth = uint8_t(bytes[24]);
  h.color_type = uint8_t(bytes[25]);
  return h;
}

// Baseline TIFF tags (value of the first entry of each tag, SHORT or LONG).
std::map<int, uint32_t> ReadTiffTags(const std::string& b) {
  std::map<int, uint32_t> tags;
  if (b.size() < 8 || b.compare(0, 2, "II") != 0 || Le16(b, 2) != 42) return tags;
  const uint32_t ifd = Le32(b, 4);
  if (ifd + 2 > b.size()) return tags;
  const int n = Le16(b, ifd);
  for (int i = 0; i < n && ifd + 2 + 12 * (i + 1) <= b.size(); ++i) {
    const size_t e = ifd + 2 + 12 * i;
    const int type = Le16(b, e + 2);
    tags[Le16(b, e)] = type == 3 ? Le16(b, e + 8) : Le32(b, e + 8);
  }
  return tags;
}

constexpr const char* kZeroErrorScenario = R"(version: 1
description: render CLI test, zero pose and pointing error
seed: 7
robot:
  checkpoints: [P3]
  pose_error: {shape: none}
  pointing_error: {pan_sigma_deg: 0, tilt_sigma_deg: 0, quantization_deg: 0}
environment: {site: tarmac, time: day, sky: clear, sun_elevation_deg: 40, sun_azimuth_deg: 200}
camera: {jpeg_quality: 90}
)";

class RenderCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(TempDir("suite"));
    fs::create_directories(*root_);
    scenario_ = new std::string((*root_ / "zero_error.yaml").string());
    WriteFileAtomic(*scenario_, kZeroErrorScenario);
    const std::string base = "render " + *scenario_ + " --checkpoint P3 --item oxygen_bay --msaa 1 --out ";
    run1_ = new CliRun(Preflight(base + (*root_ / "a").string()));
    run2_ = new CliRun(Preflight(base + (*root_ / "b").string()));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
    delete scenario_;
    delete run1_;
    delete run2_;
  }
  static fs::path* root_;
  static std::string* scenario_;
  static CliRun* run1_;
  static CliRun* run2_;
};
fs::path* RenderCli::root_ = nullptr;
std::string* RenderCli::scenario_ = nullptr;
CliRun* RenderCli::run1_ = nullptr;
CliRun* RenderCli::run2_ = nullptr;

TEST_F(RenderCli, WritesFourFilesWithTheRightSizesAndTypes) {
  ASSERT_EQ(run1_->code, 0) << run1_->err;
  const fs::path d = *root_ / "a";
  const PngHeader img = ReadPngHeader(ReadFile(d / "image.png"));
  EXPECT_EQ(img.width, 1920u);
  EXPECT_EQ(img.height, 1080u);
  EXPECT_EQ(img.bit_depth, 8);
  EXPECT_EQ(img.color_type, 2);  // truecolour RGB
  const PngHeader ins = ReadPngHeader(ReadFile(d / "instance.png"));
  EXPECT_EQ(ins.width, 1920u);
  EXPECT_EQ(ins.height, 1080u);
  EXPECT_EQ(ins.bit_depth, 16);
  EXPECT_EQ(ins.color_type, 0);  // greyscale
  const std::string tiff = ReadFile(d / "depth.tiff");
  const auto tags = ReadTiffTags(tiff);
  ASSERT_FALSE(tags.empty()) << "depth.tiff is not a little-endian TIFF";
  EXPECT_EQ(tags.at(256), 1920u);
  EXPECT_EQ(tags.at(257), 1080u);
  EXPECT_EQ(tags.at(258), 32u);  // bits per sample
  EXPECT_EQ(tags.at(277), 1u);   // one channel
  EXPECT_EQ(tags.at(339), 3u);   // IEEE float
  EXPECT_EQ(tags.at(279), 1920u * 1080u * 4u);
  EXPECT_GE(tiff.size(), tags.at(273) + tags.at(279));
  EXPECT_TRUE(fs::exists(d / "frame.json"));
  // Nothing but the four files (no staging leftovers beside or inside).
  int files = 0;
  for (const auto& e : fs::directory_iterator(d)) files += e.is_regular_file();
  EXPECT_EQ(files, 4);
  for (const auto& e : fs::directory_iterator(*root_))
    EXPECT_EQ(e.path().filename().string().find(".staging"), std::string::npos) << e.path();
}

TEST_F(RenderCli, FrameJsonHasCameraPosesAndItemOnPrincipalPoint) {
  ASSERT_EQ(run1_->code, 0) << run1_->err;
  const fs::path d = *root_ / "a";
  const auto j = nlohmann::json::parse(ReadFile(d / "frame.json"));
  EXPECT_EQ(j["image_size"][0].get<int>(), 1920);
  EXPECT_EQ(j["image_size"][1].get<int>(), 1080);
  EXPECT_EQ(j["seed"].get<uint64_t>(), 7u);
  EXPECT_EQ(j["checkpoint"], "P3");
  EXPECT_EQ(j["case_hash"].get<std::string>().size(), 16u);
  EXPECT_FALSE(j["preflight_version"].get<std::string>().empty());
  ASSERT_EQ(j["X_AC_true"].size(), 16u);
  ASSERT_EQ(j["X_AC_believed"].size(), 16u);
  // Zero pose error: true and believed camera poses coincide.
  for (int i = 0; i < 16; ++i)
    EXPECT_DOUBLE_EQ(j["X_AC_true"][i].get<double>(), j["X_AC_believed"][i].get<double>()) << i;
  EXPECT_DOUBLE_EQ(j["X_AC_true"][15].get<double>(), 1.0);
  const double cx = j["K"][0][2].get<double>(), cy = j["K"][1][2].get<double>();
  EXPECT_GT(j["K"][0][0].get<double>(), 0);
  EXPECT_TRUE(j["distortion"].contains("k1"));
  EXPECT_GE(j["zoom"].get<double>(), 1.0);

  const nlohmann::json* oxy = nullptr;
  for (const auto& v : j["visible_items"])
    if (v["item_id"] == "oxygen_bay") oxy = &v;
  ASSERT_NE(oxy, nullptr) << "oxygen_bay not among the visible items";
  EXPECT_GT((*oxy)["pixel_count"].get<int>(), 1000);
  const auto& bb = (*oxy)["bbox"];
  EXPECT_LE(bb[0].get<double>(), cx);
  EXPECT_LE(bb[1].get<double>(), cy);
  EXPECT_GE(bb[2].get<double>(), cx);
  EXPECT_GE(bb[3].get<double>(), cy);
  EXPECT_GE((*oxy)["contour"].size(), 3u);
  EXPECT_EQ((*oxy)["state"]["name"], "closed_latched");  // the nominal state
  EXPECT_FALSE((*oxy)["cut_by_border"].get<bool>());
  // The item centre projected with the true pose is the principal point (pointing is exact here).
  constexpr double kCentreTolPx = 0.5;  // no quantization or repeatability; float round-off only
  EXPECT_NEAR(j["item_center_px_true"][0].get<double>(), cx, kCentreTolPx);
  EXPECT_NEAR(j["item_center_px_true"][1].get<double>(), cy, kCentreTolPx);

  // The id table names the oxygen bay's parts with its item id.
  bool found_part = false;
  for (const auto& e : j["instance_ids"])
    if (e["item_id"] == "oxygen_bay" && e["id"].get<int>() == (*oxy)["instance_id"].get<int>()) found_part = true;
  EXPECT_TRUE(found_part);

  // Depth at the principal point: the door surface, about the camera–item distance.
  const std::string tiff = ReadFile(d / "depth.tiff");
  const auto tags = ReadTiffTags(tiff);
  const size_t u = static_cast<size_t>(std::lround(cx)), v = static_cast<size_t>(std::lround(cy));
  float depth = 0;
  std::memcpy(&depth, tiff.data() + tags.at(273) + (v * 1920 + u) * 4, 4);
  // The catalog centre is the door's centre of gravity: on the curved skin, within a few cm of
  // the surface the ray hits (measured 4 mm here).
  constexpr double kDepthTolM = 0.05;
  EXPECT_NEAR(depth, j["item_distance_m"].get<double>(), kDepthTolM);
}

// frame.json records every value the frame was made with (issue 23): the resolved world, the
// values drawn from distributions, and the effects chain as applied, so a frame can be
// labelled and reproduced from its own files.
TEST_F(RenderCli, FrameJsonRecordsTheWorldTheSampledValuesAndTheEffects) {
  ASSERT_EQ(run1_->code, 0) << run1_->err;
  const auto j = nlohmann::json::parse(ReadFile(*root_ / "a" / "frame.json"));
  EXPECT_DOUBLE_EQ(j["world"]["environment"]["sun_elevation_deg"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(j["world"]["environment"]["sun_azimuth_deg"].get<double>(), 200.0);
  EXPECT_TRUE(j["sampled"].is_object());
  EXPECT_TRUE(j["sampled"].empty());  // nothing drawn in this scenario
  const auto& e = j["camera_effects"];
  EXPECT_EQ(e["jpeg_quality"].get<int>(), 90);
  EXPECT_EQ(e["defocus_mode"], "off");
  EXPECT_TRUE(e["exposure_ev"].is_number());
  EXPECT_GT(e["full_well_e"].get<double>(), 0);  // the default sensor noise
  EXPECT_TRUE(e["noise_seed"].is_number_unsigned());
  EXPECT_FALSE(j["focus_settled"].get<bool>());
  // A drawn value: the blur radius and the sun's azimuth as sampled, in the world and as applied.
  const fs::path sc = *root_ / "sampled.yaml";
  std::string text = kZeroErrorScenario;
  text.replace(text.find("sun_azimuth_deg: 200"), 20, "sun_azimuth_deg: {uniform: [190, 210]}");
  text.replace(text.find("camera: {jpeg_quality: 90}"), 26,
               "camera: {jpeg_quality: 90, defocus_blur_px: {uniform: [1, 3]}}");
  WriteFileAtomic(sc.string(), text);
  const fs::path out = *root_ / "sampled";
  const CliRun r = Preflight("render " + sc.string() + " --checkpoint P3 --item oxygen_bay --msaa 1 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto k = nlohmann::json::parse(ReadFile(out / "frame.json"));
  const double az = k["sampled"]["environment.sun_azimuth_deg"].get<double>();
  const double blur = k["sampled"]["camera.defocus_blur_px"].get<double>();
  EXPECT_GE(az, 190.0);
  EXPECT_LE(az, 210.0);
  EXPECT_DOUBLE_EQ(k["world"]["environment"]["sun_azimuth_deg"].get<double>(), az);
  EXPECT_GE(blur, 1.0);
  EXPECT_LE(blur, 3.0);
  EXPECT_EQ(k["camera_effects"]["defocus_mode"], "uniform");
  EXPECT_DOUBLE_EQ(k["camera_effects"]["defocus_radius_px"].get<double>(), blur);
}

TEST_F(RenderCli, TwoRunsGiveIdenticalBytes) {
  ASSERT_EQ(run1_->code, 0) << run1_->err;
  ASSERT_EQ(run2_->code, 0) << run2_->err;
  for (const char* f : {"image.png", "instance.png", "depth.tiff", "frame.json"})
    EXPECT_TRUE(ReadFile(*root_ / "a" / f) == ReadFile(*root_ / "b" / f)) << f << " differs between two runs";
}

TEST_F(RenderCli, PanTiltOnACaseJson) {
  const fs::path cases = *root_ / "cases";
  const CliRun s = Preflight("sample " + *scenario_ + " --out " + cases.string());
  ASSERT_EQ(s.code, 0) << s.err;
  const fs::path out = *root_ / "pt";
  const CliRun r = Preflight("render " + (cases / "case-000000.json").string() +
                             " --checkpoint P3 --pan 90 --tilt 5 --zoom 2 --msaa 1 --timings --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("timings: build "), std::string::npos) << r.out;
  for (const char* f : {"image.png", "instance.png", "depth.tiff", "frame.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto j = nlohmann::json::parse(ReadFile(out / "frame.json"));
  EXPECT_TRUE(j["item"].is_null());
  EXPECT_NEAR(j["pan_deg"].get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j["tilt_deg"].get<double>(), 5.0, 1e-9);
  EXPECT_DOUBLE_EQ(j["zoom"].get<double>(), 2.0);
  const auto c = nlohmann::json::parse(ReadFile(cases / "case-000000.json"));
  EXPECT_EQ(j["seed"].get<uint64_t>(), c["seed"].get<uint64_t>());
  // A case is rendered with its own seed: --seed is refused.
  const CliRun bad = Preflight("render " + (cases / "case-000000.json").string() +
                               " --checkpoint P3 --pan 0 --tilt 0 --seed 3 --out " + (*root_ / "pt2").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--seed 3"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(*root_ / "pt2"));
}

struct BadCase {
  const char* args;      // after "render FILE"
  const char* expected;  // substrings of the one-line error, '|' separated
};

TEST_F(RenderCli, BadArgumentsAreOneLineExitTwoNothingWritten) {
  const BadCase cases[] = {
      {"--checkpoint P99 --item oxygen_bay", "P99|valid: P3"},
      {"--checkpoint P3 --item no_such_item", "no_such_item|oxygen_bay"},
      {"--checkpoint P3", "--item|--pan"},
      {"--checkpoint P3 --pan 10", "--tilt"},
      {"--checkpoint P3 --item oxygen_bay --zoom 30", "30|1 .. 20"},
      {"--checkpoint P3 --item oxygen_bay --pan 1 --tilt 2", "exclusive"},
  };
  for (const BadCase& c : cases) {
    const fs::path out = *root_ / "bad";
    const CliRun r = Preflight("render " + *scenario_ + " " + c.args + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.err;
    EXPECT_EQ(Lines(r.err), 1u) << c.args << ": " << r.err;
    std::string exp = c.expected;
    for (size_t p = 0; p != std::string::npos;) {
      const size_t q = exp.find('|', p);
      const std::string part = exp.substr(p, q == std::string::npos ? q : q - p);
      EXPECT_NE(r.err.find(part), std::string::npos) << c.args << ": '" << part << "' not in " << r.err;
      p = q == std::string::npos ? q : q + 1;
    }
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  const fs::path out = *root_ / "bad_file";
  const CliRun r = Preflight("render /nonexistent/scenario.yaml --checkpoint P3 --item oxygen_bay --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(Lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/scenario.yaml"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

// --- the harness mapping (scenarios/world.h), no rendering ------------------------------------

std::string ThrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(WorldMapping, DefaultCameraSectionMapsToTheEffectsChain) {
  const ResolvedWorld w;  // scenario defaults
  const EffectsParams p = WorldEffectsParams(w, 1800.0);
  EXPECT_EQ(p.defocus_mode, DefocusMode::kOff);
  EXPECT_DOUBLE_EQ(p.exposure_ev, 0.0);  // exposure_ev 0, saturation_level 1
  EXPECT_DOUBLE_EQ(p.full_well_e, kNominalFullWellE);
  EXPECT_DOUBLE_EQ(p.read_noise_dn, 1.5 * 4095.0 / 255.0);  // 8-bit DN -> 12-bit DN
  EXPECT_DOUBLE_EQ(p.black_level_dn, 2 * p.read_noise_dn);   // pedestal: 2 sigma above 0
  EXPECT_EQ(p.vignetting_mode, VignettingMode::kPolynomial);
  EXPECT_DOUBLE_EQ(p.vignetting_k1, -0.2);  // gain 0.8 at the corner
  EXPECT_EQ(p.jpeg_quality, 90);
  EXPECT_DOUBLE_EQ(p.bias, 0.5);
  EXPECT_DOUBLE_EQ(p.gain, 0.5);

  ResolvedWorld v;
  v.camera.defocus_blur_px = 3;
  v.camera.saturation_level = 0.5;
  v.camera.noise.shot_scale = 2;
  v.camera.vignetting = 0;
  const EffectsParams q = WorldEffectsParams(v, 1800.0);
  EXPECT_EQ(q.defocus_mode, DefocusMode::kUniform);
  EXPECT_DOUBLE_EQ(q.defocus_radius_px, 3.0);
  EXPECT_DOUBLE_EQ(q.exposure_ev, 1.0);  // clipping at half scale reads one stop brighter
  EXPECT_DOUBLE_EQ(q.full_well_e, kNominalFullWellE / 4);  // twice the shot-noise sigma
  EXPECT_EQ(q.vignetting_mode, VignettingMode::kOff);
}

TEST(WorldMapping, EffectsErrorsNameTheScenarioKey) {
  ResolvedWorld w;
  w.camera.jpeg_quality = 150;
  std::string m = ThrownMessage([&] { WorldEffectsParams(w, 1800.0); });
  EXPECT_EQ(m.rfind("camera.jpeg_quality: jpeg_quality = 150", 0), 0u) << m;
  ResolvedWorld x;
  x.camera.exposure_ev = 8;
  x.camera.saturation_level = 0.05;  // + log2(20) = 12.3 stops, beyond the chain's 10
  m = ThrownMessage([&] { WorldEffectsParams(x, 1800.0); });
  EXPECT_EQ(m.rfind("camera.exposure_ev", 0), 0u) << m;
  EXPECT_NE(m.find("saturation_level"), std::string::npos) << m;
}

TEST(WorldMapping, EnvironmentSpotsAndClutter) {
  ResolvedWorld w;
  w.environment.site = "tarmac";
  w.environment.time = "night";
  w.environment.sun_elevation_deg = -10;
  w.environment.sun_azimuth_deg = 90;
  SpotT<false> s;
  s.position_A = Vec3{0, -5, 3};
  s.target_A = Vec3{0, 0, 3};  // 5 m away
  s.intensity = 2;
  s.cone_deg = 40;
  s.color_temperature_k = 2000;
  w.environment.spots.push_back(s);
  const RasterEnvironment e = WorldRasterEnvironment(w, 11);
  EXPECT_EQ(e.site, RasterSite::kTarmac);
  EXPECT_EQ(e.time, RasterTime::kNight);
  EXPECT_NEAR(e.sun_elevation_rad, -10 * M_PI / 180, 1e-12);
  EXPECT_NEAR(e.sun_azimuth_rad, M_PI / 2, 1e-12);
  ASSERT_EQ(e.spots.size(), 1u);
  const SpotLight& l = e.spots[0];
  EXPECT_NEAR(l.intensity / 25.0, 2 * kClearDaySunIrradiance, 1e-9);  // irradiance at the target
  EXPECT_NEAR(l.cone_half_angle_rad, 20 * M_PI / 180, 1e-12);
  EXPECT_NEAR(l.direction_A.y(), 1.0, 1e-12);
  EXPECT_GT(l.color.x(), l.color.z());  // 2000 K is warm
  EXPECT_NEAR(e.clutter_density, 1.0, 1e-12);  // defaults 0.3 + 0.2 + 0.5
  EXPECT_NE(e.seed, WorldRasterEnvironment(w, 12).seed);
  w.environment.time = "dusk";
  EXPECT_EQ(WorldRasterEnvironment(w, 11).spots.size(), 1u);
  // By day on the tarmac the flood light is swamped by daylight (SpotT: night, hangar lights).
  w.environment.time = "day";
  EXPECT_TRUE(WorldRasterEnvironment(w, 11).spots.empty());
  w.environment.site = "hangar";
  EXPECT_EQ(WorldRasterEnvironment(w, 11).spots.size(), 1u);  // indoors, lamps count by day
  w.environment.clutter.hangar_equipment = 0.4;
  EXPECT_NEAR(WorldRasterEnvironment(w, 11).clutter_density, 0.4, 1e-12);
}

TEST(WorldMapping, CameraStationsAndAircraft) {
  ResolvedWorld w;
  w.robot.camera_height_m = 2.0;
  w.robot.pointing_error.quantization_deg = 0.5;
  w.camera.distortion = false;
  const PtzCameraConfig c = WorldPtzCamera(w);
  EXPECT_DOUBLE_EQ(c.t_RM.z(), 2.0);
  EXPECT_NEAR(c.pan_step, 0.5 * M_PI / 180, 1e-15);
  for (const ZoomCalibration& z : c.calibration) EXPECT_FALSE(z.intrinsics.HasDistortion()) << z.zoom;
  w.camera.max_zoom = 5;
  EXPECT_DOUBLE_EQ(WorldZoom(w, c, 12.0), 5.0);

  Station s;
  s.id = "P3";
  s.x_m = 4;
  s.error_dx_m = 0.5;
  w.stations.push_back(s);
  EXPECT_EQ(&FindStation(w, "P3"), &w.stations[0]);
  EXPECT_EQ(ThrownMessage([&] { FindStation(w, "P7"); }), "unknown checkpoint 'P7' (valid: P3)");
  const std::vector<StationPoses> st = WorldStations(w);
  ASSERT_EQ(st.size(), 1u);
  EXPECT_NEAR(st[0].X_AR_true.translation().x() - st[0].X_AR_believed.translation().x(), 0.5, 1e-12);

  w.aircraft.height_offset_m = 0.2;
  EXPECT_DOUBLE_EQ(WorldA320Params(w).height_offset, 0.2);
  w.aircraft.model = "other.glb";
  EXPECT_EQ(ThrownMessage([&] { WorldA320Params(w); }).rfind("aircraft.model: 'other.glb'", 0), 0u);
}

TEST(WorldMapping, BelievedCatalogUsesThePrior) {
  ResolvedWorld w;
  w.aircraft.height_offset_m = 0.2;  // the true airframe; the prior assumes 0 by default
  const Catalog truth = BuildA320Catalog(WorldA320Params(w));
  const Catalog nominal = BuildA320Catalog(A320Params{});
  const Catalog b0 = WorldBelievedCatalog(w, 5);
  ASSERT_EQ(b0.items.size(), truth.items.size());
  for (size_t i = 0; i < b0.items.size(); ++i)
    EXPECT_TRUE(b0.items[i].p_AI.isApprox(nominal.items[i].p_AI, 1e-12)) << b0.items[i].id;
  EXPECT_FALSE(b0.Item("oxygen_bay").p_AI.isApprox(truth.Item("oxygen_bay").p_AI, 1e-6))
      << "the true height offset must not leak into the prior";
  w.aircraft.prior.catalog_sigma_m = 0.05;
  const Catalog b1 = WorldBelievedCatalog(w, 5);
  const Eigen::Vector3d d = b1.Item("oxygen_bay").p_AI - nominal.Item("oxygen_bay").p_AI;
  EXPECT_GT(d.norm(), 0.0);
  // Fixed seed; 5σ√3 bounds the shift of a 3-D normal draw, so a σ scaled up (read as cm) fails.
  constexpr double kFiveSigma = 5 * 0.05 * 1.7321;
  EXPECT_LT(d.norm(), kFiveSigma);
  EXPECT_TRUE(WorldBelievedCatalog(w, 5).Item("oxygen_bay").p_AI == b1.Item("oxygen_bay").p_AI);  // seeded
}

}  // namespace
}  // namespace preflight
