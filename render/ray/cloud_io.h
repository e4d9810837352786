#pragma once
/// @file Writers for simulated scanner clouds: binary PCD v0.7, binary little-endian PLY and a
/// ground-truth side file. Bytes are a pure function of the cloud (no timestamps), written
/// atomically (sim/files.h).

#include <filesystem>
#include <string>

#include "render/ray/scanner_sim.h"

namespace preflight {

/// Binary PCD v0.7: FIELDS x y z [label], SIZE 4, TYPE F F F [U], WIDTH = N, HEIGHT 1,
/// VIEWPOINT identity, DATA binary (point-interleaved, little-endian). Points in S, metres.
/// The label field is the ground truth (SkinDefect id): leave it out of clouds given to the
/// inspector (SPEC invariant 1).
std::string EncodePcd(const ScanCloud& cloud, bool with_labels);

/// Binary little-endian PLY: element vertex N with float x y z [uint label].
std::string EncodePly(const ScanCloud& cloud, bool with_labels);

/// Ground-truth side file ("labels.bin"), little-endian:
///   char[8] "PFTRUTH1", uint64 N, then N records of
///   uint32 label, float32 true_depth_m, float32 base xyz (S), float32 true xyz (S),
///   int16 part, uint16 frame   (36 bytes per record).
std::string EncodeTruth(const ScanCloud& cloud);

/// Atomic writers. @throws InputError naming the path when it cannot be written.
void WritePcd(const std::filesystem::path& path, const ScanCloud& cloud, bool with_labels = true);
void WritePly(const std::filesystem::path& path, const ScanCloud& cloud, bool with_labels = true);
void WriteTruth(const std::filesystem::path& path, const ScanCloud& cloud);

}  // namespace preflight
