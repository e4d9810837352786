#include "scenarios/coco_rle.h"

#include <algorithm>

#include "sim/error.h"

namespace preflight {

uint64_t CocoRle::Area() const {
  uint64_t a = 0;
  for (size_t j = 1; j < counts.size(); j += 2) a += counts[j];
  return a;
}

std::array<int, 4> CocoRle::Bbox() const {
  // rleToBbox: walk the run ends; a 1-run that spans a column break makes the box full height.
  const size_t m = counts.size() / 2 * 2;
  if (m == 0 || height <= 0) return {0, 0, 0, 0};
  const uint64_t h = static_cast<uint64_t>(height);
  uint64_t xs = static_cast<uint64_t>(width), ys = h, xe = 0, ye = 0, cc = 0, xp = 0;
  for (size_t j = 0; j < m; ++j) {
    cc += counts[j];
    const uint64_t t = cc - j % 2, y = t % h, x = (t - y) / h;
    if (j % 2 == 0) {
      xp = x;
    } else if (xp < x) {
      ys = 0;
      ye = h - 1;
    }
    xs = std::min(xs, x), xe = std::max(xe, x), ys = std::min(ys, y), ye = std::max(ye, y);
  }
  return {static_cast<int>(xs), static_cast<int>(ys), static_cast<int>(xe - xs + 1), static_cast<int>(ye - ys + 1)};
}

CocoRle EncodeMask(const uint8_t* mask, int width, int height) {
  CocoRle r;
  r.width = width, r.height = height;
  uint32_t run = 0;
  bool on = false;
  for (int x = 0; x < width; ++x)
    for (int y = 0; y < height; ++y) {
      const bool v = mask[static_cast<size_t>(y) * width + x] != 0;
      if (v != on) r.counts.push_back(run), run = 0, on = v;
      ++run;
    }
  r.counts.push_back(run);
  return r;
}

std::vector<CocoRle> EncodeLabelMasks(const uint16_t* labels, int width, int height,
                                      const std::vector<int>& label_to_mask, int mask_count) {
  if (label_to_mask.size() != 65536) throw std::logic_error("EncodeLabelMasks: label_to_mask needs 65536 entries");
  std::vector<CocoRle> out(static_cast<size_t>(mask_count));
  for (CocoRle& r : out) r.width = width, r.height = height;
  // start[j]: index (column-major) where mask j's current run began. A pixel belongs to one
  // mask at most, so only the previous pixel's mask and this pixel's can change state.
  std::vector<uint32_t> start(static_cast<size_t>(mask_count), 0);
  int prev = -1;
  uint32_t t = 0;
  for (int x = 0; x < width; ++x) {
    const uint16_t* col = labels + x;
    for (int y = 0; y < height; ++y, ++t) {
      const int j = label_to_mask[col[static_cast<size_t>(y) * width]];
      if (j == prev) continue;
      if (prev >= 0) out[prev].counts.push_back(t - start[prev]), start[prev] = t;  // 1-run ends
      if (j >= 0) out[j].counts.push_back(t - start[j]), start[j] = t;              // 0-run ends
      prev = j;
    }
  }
  for (int j = 0; j < mask_count; ++j) out[j].counts.push_back(t - start[j]);
  return out;
}

std::vector<uint8_t> DecodeMask(const CocoRle& rle) {
  const uint64_t a = static_cast<uint64_t>(rle.width) * static_cast<uint64_t>(rle.height);
  uint64_t sum = 0;
  for (uint32_t c : rle.counts) sum += c;
  if (sum != a)
    throw InputError("RLE counts sum to " + std::to_string(sum) + ", expected h*w = " + std::to_string(a));
  std::vector<uint8_t> m(a, 0);
  uint64_t t = 0;
  for (size_t j = 0; j < rle.counts.size(); ++j) {
    if (j % 2 == 1)
      for (uint64_t i = t; i < t + rle.counts[j]; ++i) {
        const uint64_t x = i / rle.height, y = i % rle.height;
        m[y * rle.width + x] = 1;
      }
    t += rle.counts[j];
  }
  return m;
}

std::string RleToString(const std::vector<uint32_t>& counts) {
  std::string s;
  s.reserve(counts.size() * 3);
  for (size_t i = 0; i < counts.size(); ++i) {
    int64_t x = counts[i];
    if (i > 2) x -= counts[i - 2];  // maskApi.c: delta only from the fourth count on
    bool more = true;
    while (more) {
      char c = static_cast<char>(x & 0x1f);
      x >>= 5;  // arithmetic: a negative delta ends when only sign bits remain
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s.push_back(static_cast<char>(c + 48));
    }
  }
  return s;
}

std::vector<uint32_t> RleFromString(const std::string& text) {
  std::vector<uint32_t> cnts;
  size_t p = 0;
  while (p < text.size()) {
    int64_t x = 0;
    int k = 0;
    bool more = true;
    while (more) {
      if (p >= text.size()) throw InputError("RLE string ends inside a count at character " + std::to_string(p));
      const int c = static_cast<unsigned char>(text[p]) - 48;
      if (c < 0 || c > 63)
        throw InputError("RLE string: character " + std::to_string(p) + " is outside '0'..'o' (48..111)");
      if (k > 11) throw InputError("RLE string: count at character " + std::to_string(p) + " is too long");
      x |= static_cast<int64_t>(c & 0x1f) << (5 * k);
      more = (c & 0x20) != 0;
      ++p, ++k;
      if (!more && (c & 0x10)) x -= int64_t{1} << (5 * k);  // sign-extend (x < 2^(5k) here)
    }
    if (cnts.size() > 2) x += cnts[cnts.size() - 2];
    if (x < 0 || x > 0xffffffffLL)
      throw InputError("RLE string: count " + std::to_string(cnts.size()) + " is out of range");
    cnts.push_back(static_cast<uint32_t>(x));
  }
  return cnts;
}

}  // namespace preflight
