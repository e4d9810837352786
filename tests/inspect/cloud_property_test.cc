// Property tests of the fuselage inspector (thesis §4.5) over many seeds, at the hangar loop's
// sampling (1.9 mm, the one-shot's 30 000 points over 0.37 × 0.26 m), not at a hand-picked seed:
// every seed of a fixed, documented range must pass. When one fails, the inspector is fixed —
// the seed is never excluded (issue 25).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "inspect/cloud/fuselage_inspector.h"
#include "sim/frames.h"
#include "sim/rng.h"
#include "tests/inspect/cloud_test_clouds.h"

namespace preflight {
namespace {
using testclouds::Bump;
using testclouds::CloudSpec;
using testclouds::MakeCloud;
using testclouds::Profile;
using testclouds::Surface;

// The seeds of every property here: 50 consecutive seeds from 5000, chosen once (session 10)
// before any of them was run; none is skipped.
constexpr uint64_t kFirstSeed = 5000;
constexpr int kSeeds = 50;

constexpr double kLoopSpacing = 1.9e-3;

// Goals (issue 6 acceptance, tighter than the thesis's 5 % mean / 10 % worst against the dial
// gauge): not measured values rounded up.
constexpr double kMeanDepthErrGoal = 0.03;
constexpr double kWorstDepthErrGoal = 0.08;

// The scratch of a result when it has exactly one (else nullptr), and how many it has.
const CloudDefect* TheScratch(const CloudInspectionResult& r, int* count) {
  const CloudDefect* s = nullptr;
  *count = 0;
  for (const auto& d : r.defects)
    if (d.type == CloudDefectType::kScratch) s = &d, ++*count;
  return *count == 1 ? s : nullptr;
}

// A random dent or protrusion, 0.3–3 mm deep and 15–100 mm wide (the README's acceptance
// range), cap or Gaussian, anywhere on the cylinder patch with room for the surface fit around
// it; the patch is the hangar one-shot's footprint.
CloudSpec RandomBumpCloud(uint64_t seed, Bump* bump) {
  Rng rng(seed * 7919 + 13);
  CloudSpec c;
  c.surface = Surface::kCylinder;
  c.seed = seed;
  c.spacing = kLoopSpacing;
  c.size_x = 0.37;
  c.size_y = 0.26;
  Bump b;
  b.diameter = rng.Uniform(15e-3, 100e-3);
  b.depth = rng.Uniform(0.3e-3, 3e-3) * (rng.Uniform(0, 1) < 0.5 ? 1 : -1);
  b.profile = rng.Uniform(0, 1) < 0.5 ? Profile::kCap : Profile::kGauss;
  const double mx = 0.5 * c.size_x - 0.75 * b.diameter, my = 0.5 * c.size_y - 0.75 * b.diameter;
  b.x = rng.Uniform(-mx, mx);
  b.y = rng.Uniform(-my, my);
  c.bumps = {b};
  *bump = b;
  return c;
}

TEST(CloudProperty, RandomDentsAtLoopSpacingHaveKnownDepth) {
  FuselageInspector insp;
  double sum = 0, worst = 0;
  int found = 0;
  for (int k = 0; k < kSeeds; ++k) {
    const uint64_t seed = kFirstSeed + static_cast<uint64_t>(k);
    Bump b;
    const CloudSpec c = RandomBumpCloud(seed, &b);
    const auto r = insp.Inspect(MakeCloud(c), Eigen::Isometry3d::Identity());
    ASSERT_EQ(r.status, CloudInspectionStatus::kOk) << "seed " << seed << ": " << r.reason;
    const Eigen::Vector3d truth = testclouds::ToScanner(c, b.x, b.y, b.depth);
    const CloudDefect* best = nullptr;
    for (const auto& d : r.defects) {
      const double dist = (d.deepest_S - truth).norm();
      if (dist < 0.35 * b.diameter && (!best || dist < (best->deepest_S - truth).norm())) best = &d;
    }
    const char* kind = b.profile == Profile::kCap ? "cap" : "gauss";
    if (!best) {
      ADD_FAILURE() << "seed " << seed << ": missed " << kind << " depth " << b.depth * 1e3 << " mm D "
                    << b.diameter * 1e3 << " mm; " << r.reason;
      continue;
    }
    ++found;
    EXPECT_EQ(r.NumDefects(), 1) << "seed " << seed << ": " << r.reason;
    EXPECT_EQ(best->type, b.depth > 0 ? CloudDefectType::kDent : CloudDefectType::kProtrusion) << "seed " << seed;
    const double err = std::abs(best->depth - b.depth) / std::abs(b.depth);
    std::printf("  seed %4d %-5s depth %5.2f mm D %5.1f mm -> %7.4f mm err %5.2f %%\n", static_cast<int>(seed),
                kind, b.depth * 1e3, b.diameter * 1e3, best->depth * 1e3, 100 * err);
    sum += err;
    worst = std::max(worst, err);
  }
  ASSERT_EQ(found, kSeeds);
  std::printf("random dents, %d seeds from %d at %.1f mm: depth error mean %.2f %% worst %.2f %%\n", kSeeds,
              static_cast<int>(kFirstSeed), kLoopSpacing * 1e3, 100 * sum / kSeeds, 100 * worst);
  EXPECT_LE(sum / kSeeds, kMeanDepthErrGoal);
  EXPECT_LE(worst, kWorstDepthErrGoal);
}

// The hangar scenario's bent scratch (two legs of 61 and 72 mm, 2.6° bend, 132 mm; 1.5 mm wide,
// 0.3 mm deep: narrower than the 1.9 mm spacing, one point in ~1.3 falls in the groove, each at
// ~2σ) under 50 noise seeds. Every seed: found, as ONE scratch (before session 10: 5 seeds
// missed, 2 split in two, 1 taken for a dent), along the chord within 5°. The length within the
// bounds of cloud_scratch_length_test.cc (0.8 × arc ≤ L ≤ arc + 12 mm) is a rate: at this SNR a
// stretch of the groove is at the noise level over a section or two now and then, and its
// length cannot be told there (46 of these 50 seeds at session 10, 34 before; the four outside:
// 62, 84, 146 and 168 mm). The bound of 45 is a regression bound, not a goal. Held out (seeds
// 6000–6049, run once after the session-10 changes, never tuned on): 49 of 50 found as one
// scratch (6037 missed), 42 within the bounds; random dents 50/50, 1.04 % mean, 4.73 % worst.
TEST(CloudProperty, BentScratchLengthHoldsForEverySeed) {
  constexpr double kOverTol = 12e-3, kMinFraction = 0.8, kOrientationTol = 5 * kDegToRad;
  constexpr int kMinWithinBounds = 45;  // regression bound (46/50 measured, session 10)
  const std::vector<Eigen::Vector2d> poly = {{-0.065, -0.02}, {-0.005, -0.01}, {0.065, 0.005}};
  FuselageInspector insp;
  double shortest = 1e9, longest = 0, arc = 0;
  int within = 0;
  for (int k = 0; k < kSeeds; ++k) {
    const uint64_t seed = kFirstSeed + static_cast<uint64_t>(k);
    CloudSpec c;
    c.surface = Surface::kCylinder;
    c.seed = seed;
    c.size_x = 0.30;
    c.size_y = 0.20;
    c.spacing = kLoopSpacing;
    c.tilt = 0;
    arc = 0;
    for (size_t i = 0; i + 1 < poly.size(); ++i) {
      const Eigen::Vector2d m = 0.5 * (poly[i] + poly[i + 1]), dv = poly[i + 1] - poly[i];
      c.grooves.push_back({m.x(), m.y(), std::atan2(dv.y(), dv.x()), dv.norm(), 1.5e-3, 0.3e-3, true});
      arc += dv.norm();
    }
    const auto r = insp.Inspect(MakeCloud(c), Eigen::Isometry3d::Identity());
    ASSERT_EQ(r.status, CloudInspectionStatus::kOk) << "seed " << seed << ": " << r.reason;
    int scratches = 0;
    const CloudDefect* s = TheScratch(r, &scratches);
    EXPECT_EQ(r.NumDefects(), 1) << "seed " << seed << ": " << r.reason;
    if (scratches != 1) {
      ADD_FAILURE() << "seed " << seed << ": " << scratches << " scratches; " << r.reason;
      continue;
    }
    const bool ok = s->length <= arc + kOverTol && s->length >= kMinFraction * arc;
    within += ok;
    std::printf("  seed %4d: L %.1f mm (true %.1f)%s\n", static_cast<int>(seed), s->length * 1e3, arc * 1e3,
                ok ? "" : "  outside the tight bounds");
    shortest = std::min(shortest, s->length);
    longest = std::max(longest, s->length);
    const Eigen::Vector3d a = testclouds::ToScanner(c, poly.front().x(), poly.front().y()),
                          b = testclouds::ToScanner(c, poly.back().x(), poly.back().y());
    const double cosang = std::abs(s->direction_S.dot((b - a).normalized()));
    EXPECT_LT(std::acos(std::min(1.0, cosang)), kOrientationTol) << "seed " << seed;
  }
  std::printf("bent scratch, %d seeds: L %.1f–%.1f mm of %.1f; %d within the bounds\n", kSeeds, shortest * 1e3,
              longest * 1e3, arc * 1e3, within);
  EXPECT_GE(within, kMinWithinBounds);
}

// Random straight scratches at the loop's spacing: 40–120 mm long, 1.5–4 mm wide, 0.25–0.6 mm
// deep (the hangar scratch is the hardest corner: 1.5 × 0.3 mm), any orientation, anywhere on
// the patch. Every seed: found as one scratch, its direction within 5° (the issue-6 acceptance).
// The length is reported (same bounds as above), not asserted per seed. Nothing was tuned on
// this test (written after the scratch changes): seeds 5000–5049 50/50 found, worst 2.27°, 50/50
// lengths within the bounds; seeds 6000–6049 (held out, run once) 49/50 — seed 6004, a 46 mm ×
// 1.6 mm × 0.28 mm groove, is not seen (the line detector's z ≈ 4 per 40 mm window is at its
// threshold there), worst 1.91°.
TEST(CloudProperty, RandomStraightScratchesAreFoundAlongTheirDirection) {
  constexpr double kOrientationTol = 5 * kDegToRad;
  FuselageInspector insp;
  int within = 0;
  double worst_deg = 0;
  for (int k = 0; k < kSeeds; ++k) {
    const uint64_t seed = kFirstSeed + static_cast<uint64_t>(k);
    Rng rng(seed * 104729 + 7);
    CloudSpec c;
    c.surface = Surface::kCylinder;
    c.seed = seed;
    c.spacing = kLoopSpacing;
    c.size_x = 0.37;
    c.size_y = 0.26;
    const double len = rng.Uniform(40e-3, 120e-3), width = rng.Uniform(1.5e-3, 4e-3);
    const double depth = rng.Uniform(0.25e-3, 0.6e-3), angle = rng.Uniform(0, M_PI);
    const double hx = 0.5 * (c.size_x - len) - 0.02, hy = 0.5 * (c.size_y - len * std::abs(std::sin(angle))) - 0.02;
    const double x = rng.Uniform(-hx, hx), y = rng.Uniform(-std::max(hy, 0.0), std::max(hy, 0.0));
    c.grooves = {{x, y, angle, len, width, depth, true}};
    const auto r = insp.Inspect(MakeCloud(c), Eigen::Isometry3d::Identity());
    ASSERT_EQ(r.status, CloudInspectionStatus::kOk) << "seed " << seed << ": " << r.reason;
    int scratches = 0;
    const CloudDefect* s = TheScratch(r, &scratches);
    EXPECT_EQ(r.NumDefects(), 1) << "seed " << seed << ": " << r.reason;
    if (scratches != 1) {
      ADD_FAILURE() << "seed " << seed << ": " << scratches << " scratches (L " << len * 1e3 << " W " << width * 1e3
                    << " d " << depth * 1e3 << " mm, " << angle / kDegToRad << " deg); " << r.reason;
      continue;
    }
    const Eigen::Vector3d a = testclouds::ToScanner(c, x - 0.5 * len * std::cos(angle), y - 0.5 * len * std::sin(angle)),
                          b = testclouds::ToScanner(c, x + 0.5 * len * std::cos(angle), y + 0.5 * len * std::sin(angle));
    const double err = std::acos(std::min(1.0, std::abs(s->direction_S.dot((b - a).normalized()))));
    worst_deg = std::max(worst_deg, err / kDegToRad);
    EXPECT_LT(err, kOrientationTol) << "seed " << seed;
    within += s->length <= len + 12e-3 && s->length >= 0.8 * len;
  }
  std::printf("straight scratches, %d seeds: direction error worst %.2f deg; length within the bounds %d\n", kSeeds,
              worst_deg, within);
}

// A defect-free skin patch (the one-shot's footprint on the fuselage cylinder) under 50 noise
// seeds: no defect of any kind (the false-alarm side of the two properties above).
TEST(CloudProperty, CleanSkinGivesNoDefectForEverySeed) {
  FuselageInspector insp;
  for (int k = 0; k < kSeeds; ++k) {
    CloudSpec c;
    c.surface = Surface::kCylinder;
    c.seed = kFirstSeed + static_cast<uint64_t>(k);
    c.spacing = kLoopSpacing;
    c.size_x = 0.37;
    c.size_y = 0.26;
    const auto r = insp.Inspect(MakeCloud(c), Eigen::Isometry3d::Identity());
    ASSERT_EQ(r.status, CloudInspectionStatus::kOk) << "seed " << c.seed << ": " << r.reason;
    EXPECT_EQ(r.defects.size(), 0u) << "seed " << c.seed << ": " << r.reason;
  }
}

}  // namespace
}  // namespace preflight
