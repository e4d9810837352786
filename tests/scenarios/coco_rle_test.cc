// COCO compressed RLE (scenarios/coco_rle.h) against the reference's definition: fixtures worked
// out by hand from cocoapi common/maskApi.c (rleEncode: column-major runs starting with 0s;
// rleToString: delta from the 4th count, 5 bits per character + 48, 0x20 = more, 0x10 = sign),
// and a decoder written here from that text, independently of the one in scenarios/.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "scenarios/coco_rle.h"
#include "sim/error.h"
#include "sim/rng.h"

namespace preflight {
namespace {

// The test's own decoder: string -> counts -> row-major mask.
std::vector<uint8_t> ReferenceDecode(const std::string& s, int h, int w) {
  std::vector<long long> cnts;
  size_t p = 0;
  while (p < s.size()) {
    long long x = 0;
    int shift = 0;
    for (;;) {
      const int c = s[p++] - 48;
      x |= static_cast<long long>(c & 31) << shift;
      shift += 5;
      if (!(c & 32)) {
        if (c & 16) x -= 1LL << shift;  // sign-extend: the value's top bit was set
        break;
      }
    }
    if (cnts.size() >= 3) x += cnts[cnts.size() - 2];
    cnts.push_back(x);
  }
  std::vector<uint8_t> m(static_cast<size_t>(h) * w, 0);
  long long pos = 0;
  for (size_t i = 0; i < cnts.size(); ++i) {
    for (long long t = pos; t < pos + cnts[i]; ++t)
      if (i % 2) m[static_cast<size_t>((t % h) * w + t / h)] = 1;
    pos += cnts[i];
  }
  EXPECT_EQ(pos, static_cast<long long>(h) * w) << "counts must cover the image";
  return m;
}

TEST(CocoRle, HandComputedReferenceStrings) {
  // 2x2 (h = w = 2), row-major [[0, 1], [1, 0]]: column-major 0,1,1,0 -> counts 1,2,1 -> "121".
  const std::vector<uint8_t> m = {0, 1, 1, 0};
  const CocoRle r = EncodeMask(m.data(), 2, 2);
  EXPECT_EQ(r.counts, (std::vector<uint32_t>{1, 2, 1}));
  EXPECT_EQ(RleToString(r.counts), "121");
  // 100 = 4 + 3*32: first character 4|0x20 = 36 -> 'T', then 3 -> '3'.
  EXPECT_EQ(RleToString({100}), "T3");
  // 16 has bit 0x10 set, so a second character is needed to say "positive": '`' (16|32 = 48+48), '0'.
  EXPECT_EQ(RleToString({16}), "`0");
  // Deltas from the 4th count: 3,5,10 as is, then 2-5 = -3 and 7-10 = -3, each 29 = 'M'.
  EXPECT_EQ(RleToString({3, 5, 10, 2, 7}), "35:MM");
  EXPECT_EQ(RleFromString("35:MM"), (std::vector<uint32_t>{3, 5, 10, 2, 7}));
  EXPECT_EQ(RleFromString("`0"), (std::vector<uint32_t>{16}));
  // A first pixel that is set starts with a 0-long run of zeros.
  const std::vector<uint8_t> first = {1, 0, 0, 0};
  EXPECT_EQ(EncodeMask(first.data(), 2, 2).counts, (std::vector<uint32_t>{0, 1, 3}));
  // An empty mask is one run; its box is zeros.
  const std::vector<uint8_t> none(6, 0);
  const CocoRle e = EncodeMask(none.data(), 3, 2);
  EXPECT_EQ(e.counts, (std::vector<uint32_t>{6}));
  EXPECT_EQ(e.Area(), 0u);
  EXPECT_EQ(e.Bbox(), (std::array<int, 4>{0, 0, 0, 0}));
}

TEST(CocoRle, RandomMasksRoundTripThroughAnIndependentDecoder) {
  Rng rng(19);
  for (int trial = 0; trial < 200; ++trial) {
    const int w = static_cast<int>(rng.UniformInt(1, 70)), h = static_cast<int>(rng.UniformInt(1, 50));
    std::vector<uint8_t> m(static_cast<size_t>(w) * h);
    // Blobs and noise: long runs (multi-character counts, negative and positive deltas).
    const double p = rng.Uniform(0.0, 1.0);
    const int x0 = static_cast<int>(rng.UniformInt(0, w - 1)), y0 = static_cast<int>(rng.UniformInt(0, h - 1));
    const int r = static_cast<int>(rng.UniformInt(0, 30));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        m[y * w + x] = ((x - x0) * (x - x0) + (y - y0) * (y - y0) <= r * r) != (rng.Uniform() < p * 0.1);
    const CocoRle rle = EncodeMask(m.data(), w, h);
    const std::string s = RleToString(rle.counts);
    ASSERT_EQ(ReferenceDecode(s, h, w), m) << "trial " << trial << " " << w << "x" << h << " '" << s << "'";
    EXPECT_EQ(RleFromString(s), rle.counts);
    EXPECT_EQ(DecodeMask(rle), m);
    // Area and box against the pixels.
    uint64_t area = 0;
    int xmin = w, ymin = h, xmax = -1, ymax = -1;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (m[y * w + x]) ++area, xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
    EXPECT_EQ(rle.Area(), area);
    if (area) {
      EXPECT_EQ(rle.Bbox(), (std::array<int, 4>{xmin, ymin, xmax - xmin + 1, ymax - ymin + 1})) << trial;
    }
  }
}

TEST(CocoRle, LabelImageGivesEachLabelsMask) {
  Rng rng(7);
  const int w = 57, h = 33;
  std::vector<uint16_t> labels(static_cast<size_t>(w) * h);
  for (auto& l : labels) l = static_cast<uint16_t>(rng.UniformInt(0, 5) == 0 ? 65535 : rng.UniformInt(0, 4));
  std::vector<int> lut(65536, -1);
  lut[1] = 0, lut[2] = 1, lut[3] = 1, lut[65535] = 2;  // labels 2 and 3 are one mask; 0 and 4 none
  const std::vector<CocoRle> masks = EncodeLabelMasks(labels.data(), w, h, lut, 4);
  ASSERT_EQ(masks.size(), 4u);
  for (int j = 0; j < 4; ++j) {
    std::vector<uint8_t> m(labels.size());
    for (size_t i = 0; i < labels.size(); ++i) m[i] = lut[labels[i]] == j;
    EXPECT_EQ(masks[j], EncodeMask(m.data(), w, h)) << "mask " << j;
  }
  EXPECT_EQ(masks[3].counts, (std::vector<uint32_t>{static_cast<uint32_t>(w * h)}));
}

TEST(CocoRle, MalformedStringsAreNamedErrors) {
  try {
    RleFromString("1~");
    FAIL() << "accepted '~'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("character 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RleFromString("T"), InputError);  // 0x20 set: the count continues past the end
}

}  // namespace
}  // namespace preflight
