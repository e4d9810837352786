#pragma once
/// @file COCO run-length masks (issue 19), in the exact encoding pycocotools writes
/// (cocoapi common/maskApi.c, rleEncode / rleToString / rleFrString / rleArea / rleToBbox):
///
/// - the mask is read in column-major (Fortran) order: pixel (x, y) of an h×w image is element
///   x·h + y;
/// - `counts` alternate runs of 0s and 1s and always start with a run of 0s (0 long when the
///   first pixel is set); their sum is h·w;
/// - the compressed string: count i is replaced by count i − count i−2 for i > 2 (not for the
///   first three), then written 5 bits at a time, least significant first, as the characters
///   48 + (bits | 0x20 when more follow); the last character of a count carries its sign in bit
///   0x10 (a LEB128-like code over 6-bit characters, so a negative delta ends in a set 0x10).
///
/// JSON: {"size": [h, w], "counts": "<string>"}; area = sum of the odd counts; bbox [x, y, w, h]
/// in pixels, x, y the first set column/row, w, h the inclusive extent.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace preflight {

/// One mask as COCO run lengths.
struct CocoRle {
  int height = 0, width = 0;
  std::vector<uint32_t> counts;  ///< alternating 0-runs and 1-runs, column-major, starting with 0s

  /// Pixels set (rleArea).
  uint64_t Area() const;
  /// [x, y, w, h] of the set pixels (rleToBbox; all 0 for an empty mask).
  std::array<int, 4> Bbox() const;
  bool operator==(const CocoRle& o) const { return height == o.height && width == o.width && counts == o.counts; }
};

/// Encodes a row-major mask (`mask[y * width + x] != 0` is set).
CocoRle EncodeMask(const uint8_t* mask, int width, int height);

/// Encodes many masks of one label image in one column-major pass: mask j holds the pixels whose
/// label maps to j (`label_to_mask[label] == j`, −1 = no mask). `labels` is row-major,
/// width·height 16-bit values (the instance image); `label_to_mask` has 65536 entries.
/// Returns `mask_count` masks (an absent one is all zeros).
std::vector<CocoRle> EncodeLabelMasks(const uint16_t* labels, int width, int height,
                                      const std::vector<int>& label_to_mask, int mask_count);

/// Row-major 0/1 mask of `rle` (rleDecode). @throws InputError when the counts do not sum to h·w.
std::vector<uint8_t> DecodeMask(const CocoRle& rle);

/// The compressed counts string (rleToString).
std::string RleToString(const std::vector<uint32_t>& counts);
/// Inverse of RleToString (rleFrString). @throws InputError for a character outside 48..111 or
/// a truncated count, naming the position.
std::vector<uint32_t> RleFromString(const std::string& text);

}  // namespace preflight
