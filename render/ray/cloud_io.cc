#include "render/ray/cloud_io.h"

#include <cstdint>
#include <cstring>

#include "sim/files.h"

namespace preflight {
namespace {

// Explicit little-endian serialization (independent of the host byte order).
void PutU32(std::string* s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void PutU16(std::string* s, uint16_t v) {
  s->push_back(static_cast<char>(v & 0xFF));
  s->push_back(static_cast<char>(v >> 8));
}
void PutU64(std::string* s, uint64_t v) {
  for (int i = 0; i < 8; ++i) s->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void PutF32(std::string* s, float f) {
  uint32_t v;
  std::memcpy(&v, &f, 4);
  PutU32(s, v);
}
void PutVec(std::string* s, const Eigen::Vector3f& p) {
  PutF32(s, p.x());
  PutF32(s, p.y());
  PutF32(s, p.z());
}

}  // namespace

std::string EncodePcd(const ScanCloud& cloud, bool with_labels) {
  const size_t n = cloud.points_S.size();
  std::string s;
  s += "# .PCD v0.7 - Point Cloud Data file format\n";
  s += "VERSION 0.7\n";
  s += with_labels ? "FIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                   : "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  s += "WIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n";
  s += "POINTS " + std::to_string(n) + "\nDATA binary\n";
  s.reserve(s.size() + n * (with_labels ? 16 : 12));
  for (size_t i = 0; i < n; ++i) {
    PutVec(&s, cloud.points_S[i]);
    if (with_labels) PutU32(&s, cloud.labels[i]);
  }
  return s;
}

std::string EncodePly(const ScanCloud& cloud, bool with_labels) {
  const size_t n = cloud.points_S.size();
  std::string s;
  s += "ply\nformat binary_little_endian 1.0\ncomment preflight simulated scan, frame S, metres\n";
  s += "element vertex " + std::to_string(n) + "\n";
  s += "property float x\nproperty float y\nproperty float z\n";
  if (with_labels) s += "property uint label\n";
  s += "end_header\n";
  s.reserve(s.size() + n * (with_labels ? 16 : 12));
  for (size_t i = 0; i < n; ++i) {
    PutVec(&s, cloud.points_S[i]);
    if (with_labels) PutU32(&s, cloud.labels[i]);
  }
  return s;
}

std::string EncodeTruth(const ScanCloud& cloud) {
  const size_t n = cloud.points_S.size();
  std::string s = "PFTRUTH1";
  PutU64(&s, n);
  s.reserve(s.size() + n * 36);
  for (size_t i = 0; i < n; ++i) {
    PutU32(&s, cloud.labels[i]);
    PutF32(&s, cloud.true_depth_m[i]);
    PutVec(&s, cloud.base_points_S[i]);
    PutVec(&s, cloud.true_points_S[i]);
    PutU16(&s, static_cast<uint16_t>(cloud.parts[i]));
    PutU16(&s, cloud.frames[i]);
  }
  return s;
}

void WritePcd(const std::filesystem::path& path, const ScanCloud& cloud, bool with_labels) {
  WriteFileAtomic(path, EncodePcd(cloud, with_labels));
}
void WritePly(const std::filesystem::path& path, const ScanCloud& cloud, bool with_labels) {
  WriteFileAtomic(path, EncodePly(cloud, with_labels));
}
void WriteTruth(const std::filesystem::path& path, const ScanCloud& cloud) {
  WriteFileAtomic(path, EncodeTruth(cloud));
}

}  // namespace preflight
