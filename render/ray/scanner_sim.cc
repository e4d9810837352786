#include "render/ray/scanner_sim.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sim/parallel.h"
#include "sim/error.h"
#include "sim/rng.h"
#include "sim/scanner_rig.h"

namespace preflight {
namespace {

std::string Num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// Deterministic part of one lattice sample: geometry, visibility and keep probability.
struct Sample {
  bool valid = false;  // in range, facing both, lit by the projector
  bool in_range = false;
  double keep = 0;     // dropout keep probability
  double depth = 0;    // z_S
  double cos_cam = 1;
};

// Evaluates the unit viewing rays d_S of one frame: closest hits (packets), then the shadow
// rays toward the projector of the candidates (packets), then the keep probabilities.
void EvaluateRays(const RayCaster& caster, const ScannerModel& m, const Eigen::Isometry3d& X_AS,
                  const Eigen::Vector3d& p_AP, const std::vector<Eigen::Vector3d>& d_S, int threads,
                  std::vector<Sample>* samples, std::vector<RayHit>* hits) {
  const size_t n = d_S.size();
  std::vector<Ray> rays(n);
  for (size_t k = 0; k < n; ++k) {
    rays[k].origin_A = X_AS.translation();
    rays[k].dir_A = X_AS.linear() * d_S[k];
    rays[k].tnear = 0;
    rays[k].tfar = m.max_range_m / d_S[k].z() * 1.001;
  }
  caster.IntersectBatch(rays, hits, threads);
  samples->assign(n, Sample());
  const double cos_max = std::cos(m.max_incidence_rad);
  std::vector<Ray> shadows;
  std::vector<size_t> owner;
  std::vector<double> cos_proj;
  shadows.reserve(n);
  for (size_t k = 0; k < n; ++k) {
    const RayHit& h = (*hits)[k];
    Sample& s = (*samples)[k];
    if (!h.hit) continue;
    s.depth = h.t * d_S[k].z();
    if (s.depth < m.min_range_m || s.depth > m.max_range_m) continue;
    s.in_range = true;
    const Eigen::Vector3d nrm = h.front_face ? h.n_A : Eigen::Vector3d(-h.n_A);
    s.cos_cam = -rays[k].dir_A.dot(nrm);
    if (s.cos_cam <= cos_max) continue;
    const Eigen::Vector3d to_p = p_AP - h.p_A;
    const double dist = to_p.norm();
    const Eigen::Vector3d l = to_p / dist;
    const double cp = nrm.dot(l);
    if (cp <= cos_max) continue;  // grazing or behind the surface: self-shadow
    Ray sh;
    sh.origin_A = RayCaster::SpawnOrigin(h, l);
    sh.dir_A = l;
    sh.tnear = 0;
    sh.tfar = dist;
    shadows.push_back(sh);
    owner.push_back(k);
    cos_proj.push_back(cp);
  }
  std::vector<uint8_t> occluded;
  caster.OccludedBatch(shadows, &occluded, threads);
  for (size_t q = 0; q < shadows.size(); ++q) {
    if (occluded[q]) continue;  // triangulation shadow
    Sample& s = (*samples)[owner[q]];
    s.valid = true;
    s.keep = m.KeepProbability(caster.ScannerReflectance((*hits)[owner[q]].part_index), cos_proj[q], s.depth);
  }
}

struct FramePoint {
  Eigen::Vector3f p_S, true_S, base_S;
  uint32_t label;
  float true_depth;
  int16_t part;
};

struct FrameResult {
  std::vector<FramePoint> points;
  double working_distance = 0;
};

// Scans one frame at X_AS (true). `phase` in [0,1)² shifts the lattice (sweep frames).
FrameResult ScanFrame(const RayCaster& caster, const ScannerModel& m, const Eigen::Isometry3d& X_AS, int target,
                      uint64_t frame_seed, const Eigen::Vector2d& phase, int threads) {
  FrameResult out;
  const Eigen::Vector3d p_AP = X_AS * m.p_SP;
  const double tx = std::tan(0.5 * m.hfov_rad), ty = std::tan(0.5 * m.vfov_rad);
  // 1. Probe grid: working distance and expected yield. Small frames (sweeps) need fewer
  // probes than the configured grid: at most about half the target, at least 16 x 12.
  int pc = m.probe_cols, pr = m.probe_rows;
  if (target > 0 && 2.0 * pc * pr > target) {
    const double s = std::sqrt(std::max(192.0, 0.5 * target) / (static_cast<double>(pc) * pr));
    if (s < 1) {
      pc = std::max(16, static_cast<int>(std::lround(pc * s)));
      pr = std::max(12, static_cast<int>(std::lround(pr * s)));
    }
  }
  std::vector<Eigen::Vector3d> probe_dirs;
  probe_dirs.reserve(static_cast<size_t>(pc) * pr);
  for (int j = 0; j < pr; ++j)
    for (int i = 0; i < pc; ++i)
      probe_dirs.push_back(
          Eigen::Vector3d(tx * (2.0 * (i + 0.5) / pc - 1.0), ty * (2.0 * (j + 0.5) / pr - 1.0), 1.0).normalized());
  std::vector<Sample> probe;
  std::vector<RayHit> probe_hits;
  EvaluateRays(caster, m, X_AS, p_AP, probe_dirs, threads, &probe, &probe_hits);
  std::vector<double> depths;
  double keep_sum = 0;
  for (const Sample& s : probe) {
    if (s.in_range) depths.push_back(s.depth);
    if (s.valid) keep_sum += s.keep;
  }
  if (depths.empty() || keep_sum <= 0) return out;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  const double z_work = depths[depths.size() / 2];
  out.working_distance = z_work;
  const double yield = keep_sum / (static_cast<double>(pc) * pr);
  // 2. Lattice: focal length (in lattice cells per unit tan) for the resolution at z_work,
  // coarsened uniformly to meet the target count.
  double f = z_work / m.resolution_m;
  const double full_expected = yield * (2 * tx * f) * (2 * ty * f);
  if (target > 0 && full_expected > target) f /= std::sqrt(full_expected / target);
  const int nu = std::max(1, static_cast<int>(std::floor(2 * tx * f)));
  const int nv = std::max(1, static_cast<int>(std::floor(2 * ty * f)));
  // 3. Blocks of rows in fixed chunks (packets inside a block), one Rng per row.
  std::vector<std::vector<FramePoint>> rows(nv);
  const Eigen::Isometry3d X_SA = X_AS.inverse();
  const int rows_per_chunk = std::max(1, static_cast<int>(4096 / nu));
  const size_t chunks = (nv + rows_per_chunk - 1) / rows_per_chunk;
  ParallelChunks(chunks, threads, [&](size_t c) {
    const int j0 = static_cast<int>(c) * rows_per_chunk, j1 = std::min(nv, j0 + rows_per_chunk);
    std::vector<Eigen::Vector3d> dirs;
    dirs.reserve(static_cast<size_t>(j1 - j0) * nu);
    for (int j = j0; j < j1; ++j) {
      const double y = (j + phase.y() - 0.5 * nv) / f;
      for (int i = 0; i < nu; ++i) dirs.push_back(Eigen::Vector3d((i + phase.x() - 0.5 * nu) / f, y, 1.0).normalized());
    }
    std::vector<Sample> samples;
    std::vector<RayHit> hits;
    EvaluateRays(caster, m, X_AS, p_AP, dirs, 1, &samples, &hits);
    for (int j = j0; j < j1; ++j) {
      Rng rng(DeriveSeed(frame_seed, static_cast<uint64_t>(j)));
      for (int i = 0; i < nu; ++i) {
        // Fixed number of draws per lattice cell so one cell's outcome never shifts another's.
        const double u_drop = rng.Uniform();
        const double z_noise = rng.Normal();
        const size_t k = static_cast<size_t>(j - j0) * nu + i;
        const Sample& s = samples[k];
        if (!s.valid || u_drop >= s.keep) continue;
        const RayHit& h = hits[k];
        const double sigma = m.RangeSigma(s.depth, std::acos(std::clamp(s.cos_cam, -1.0, 1.0)));
        const double t_meas = h.t + sigma * z_noise;
        FramePoint p;
        p.p_S = (t_meas * dirs[k]).cast<float>();
        p.true_S = (X_SA * h.p_A).cast<float>();
        p.base_S = (X_SA * h.p_base_A).cast<float>();
        p.label = h.feature_id;
        p.true_depth = static_cast<float>(h.true_depth_m);
        p.part = static_cast<int16_t>(h.part_index);
        rows[j].push_back(p);
      }
    }
  });
  size_t total = 0;
  for (const auto& r : rows) total += r.size();
  out.points.reserve(total);
  for (auto& r : rows) out.points.insert(out.points.end(), r.begin(), r.end());
  return out;
}

void Append(ScanCloud* cloud, const FrameResult& fr, uint16_t frame, const Eigen::Isometry3d& X_SrefSf_believed,
            const Eigen::Isometry3d& X_SrefSf_true, bool identity) {
  for (const FramePoint& p : fr.points) {
    if (identity) {
      cloud->points_S.push_back(p.p_S);
      cloud->true_points_S.push_back(p.true_S);
      cloud->base_points_S.push_back(p.base_S);
    } else {
      cloud->points_S.push_back((X_SrefSf_believed * p.p_S.cast<double>()).cast<float>());
      cloud->true_points_S.push_back((X_SrefSf_true * p.true_S.cast<double>()).cast<float>());
      cloud->base_points_S.push_back((X_SrefSf_true * p.base_S.cast<double>()).cast<float>());
    }
    cloud->labels.push_back(p.label);
    cloud->true_depth_m.push_back(p.true_depth);
    cloud->parts.push_back(p.part);
    cloud->frames.push_back(frame);
  }
}

}  // namespace

bool ScannerModel::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "scanner model: " + m;
    return false;
  };
  if (!(hfov_rad > 0 && hfov_rad < 3.0)) return fail("hfov_rad = " + Num(hfov_rad) + " must be in (0, 3)");
  if (!(vfov_rad > 0 && vfov_rad < 3.0)) return fail("vfov_rad = " + Num(vfov_rad) + " must be in (0, 3)");
  if (!(min_range_m > 0 && max_range_m > min_range_m))
    return fail("range [" + Num(min_range_m) + ", " + Num(max_range_m) + "] m must satisfy 0 < min < max");
  if (!(resolution_m > 0)) return fail("resolution_m = " + Num(resolution_m) + " must be > 0");
  if (!(sigma_m >= 0)) return fail("sigma_m = " + Num(sigma_m) + " must be >= 0");
  if (!(sigma_ref_range_m > 0)) return fail("sigma_ref_range_m must be > 0");
  if (!(max_incidence_rad > 0 && max_incidence_rad <= M_PI / 2))
    return fail("max_incidence_rad = " + Num(max_incidence_rad) + " must be in (0, pi/2]");
  if (!(full_signal > min_signal)) return fail("full_signal must be > min_signal");
  if (!(random_dropout >= 0 && random_dropout < 1))
    return fail("random_dropout = " + Num(random_dropout) + " must be in [0, 1)");
  if (target_points < 0) return fail("target_points = " + std::to_string(target_points) + " must be >= 0");
  if (probe_cols < 4 || probe_rows < 4) return fail("probe grid must be at least 4 x 4");
  if (!p_SP.allFinite()) return fail("p_SP must be finite");
  const double cells = (2 * std::tan(0.5 * hfov_rad) * max_range_m / resolution_m) *
                       (2 * std::tan(0.5 * vfov_rad) * max_range_m / resolution_m);
  if (cells > 5e7) return fail("resolution_m = " + Num(resolution_m) + " gives more than 5e7 rays per frame");
  return true;
}

double ScannerModel::RangeSigma(double depth_m, double incidence_rad) const {
  const double c = std::max(std::cos(incidence_rad), std::cos(max_incidence_rad));
  return sigma_m * std::pow(depth_m / sigma_ref_range_m, sigma_range_exponent) / std::pow(c, sigma_incidence_exponent);
}

double ScannerModel::KeepProbability(double reflectance, double cos_projector, double depth_m) const {
  const double r = sigma_ref_range_m / depth_m;
  const double s = reflectance * cos_projector * r * r;
  return std::clamp((s - min_signal) / (full_signal - min_signal), 0.0, 1.0) * (1.0 - random_dropout);
}

ScannerModel ScannerModelFromRig(const ScannerRigConfig& rig) {
  std::string err;
  if (!rig.IsValid(&err)) throw InputError(err);
  ScannerModel m;
  m.hfov_rad = rig.hfov;
  m.vfov_rad = rig.vfov;
  m.min_range_m = rig.range_min;
  m.max_range_m = rig.range_max;
  m.resolution_m = rig.resolution;
  m.sigma_m = rig.accuracy;
  m.p_SP = X_SL(rig).translation();
  return m;
}

bool SweepOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "scan sweep: " + m;
    return false;
  };
  if (frames < 1 || frames > 65535) return fail("frames = " + std::to_string(frames) + " must be in [1, 65535]");
  if (!(std::abs(pan_range_rad) < M_PI)) return fail("pan_range_rad = " + Num(pan_range_rad) + " must be < pi");
  if (!(axis_S.norm() > 0)) return fail("axis_S must be non-zero");
  if (target_points < 0) return fail("target_points must be >= 0");
  if (!(registration_sigma_rad >= 0 && registration_sigma_m >= 0)) return fail("registration sigmas must be >= 0");
  return true;
}

std::vector<Eigen::Isometry3d> PanSweepPoses(const Eigen::Isometry3d& X_AS_centre, const SweepOptions& o) {
  std::vector<Eigen::Isometry3d> poses;
  const Eigen::Vector3d axis = o.axis_S.normalized();
  for (int f = 0; f < o.frames; ++f) {
    const double a = o.frames > 1 ? o.pan_range_rad * (static_cast<double>(f) / (o.frames - 1) - 0.5) : 0.0;
    // Rotation about the pivot: X_SSf = T(pivot) R T(−pivot).
    Eigen::Isometry3d X_SSf = Eigen::Isometry3d::Identity();
    X_SSf.linear() = Eigen::AngleAxisd(a, axis).toRotationMatrix();
    X_SSf.translation() = o.p_S_pivot - X_SSf.linear() * o.p_S_pivot;
    poses.push_back(X_AS_centre * X_SSf);
  }
  return poses;
}

ScanCloud ScanOneShot(const RayCaster& caster, const ScannerModel& model, const Eigen::Isometry3d& X_AS,
                      uint64_t seed, int num_threads) {
  std::string err;
  if (!model.IsValid(&err)) throw InputError(err);
  const int threads = num_threads > 0 ? num_threads : caster.num_threads();
  const FrameResult fr = ScanFrame(caster, model, X_AS, model.target_points, DeriveSeed(seed, uint64_t{0}),
                                   Eigen::Vector2d(0.5, 0.5), threads);
  ScanCloud cloud;
  cloud.X_AS = X_AS;
  cloud.X_AS_frames_true = {X_AS};
  cloud.X_AS_frames_believed = {X_AS};
  cloud.frame_working_distance_m = {fr.working_distance};
  Append(&cloud, fr, 0, Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity(), true);
  return cloud;
}

ScanCloud ScanSweep(const RayCaster& caster, const ScannerModel& model, const Eigen::Isometry3d& X_AS_ref,
                    const std::vector<Eigen::Isometry3d>& X_AS_frames, const SweepOptions& options, uint64_t seed,
                    int num_threads) {
  std::string err;
  if (!model.IsValid(&err)) throw InputError(err);
  if (!options.IsValid(&err)) throw InputError(err);
  if (X_AS_frames.empty() || X_AS_frames.size() > 65535)
    throw InputError("scan sweep: " + std::to_string(X_AS_frames.size()) + " frame poses (need 1 to 65535)");
  const int threads = num_threads > 0 ? num_threads : caster.num_threads();
  const size_t nf = X_AS_frames.size();
  const int per_frame =
      options.target_points > 0 ? std::max(1, static_cast<int>((options.target_points + nf - 1) / nf)) : 0;
  std::vector<FrameResult> results(nf);
  std::vector<Eigen::Isometry3d> believed(nf);
  const uint64_t frames_seed = DeriveSeed(seed, "sweep_frames");
  const uint64_t reg_seed = DeriveSeed(seed, "registration");
  ParallelChunks(nf, threads, [&](size_t f) {
    Rng frng(DeriveSeed(frames_seed, static_cast<uint64_t>(f)));
    const Eigen::Vector2d phase(frng.Uniform(), frng.Uniform());
    results[f] = ScanFrame(caster, model, X_AS_frames[f], per_frame, DeriveSeed(frames_seed, ~uint64_t(f)), phase, 1);
    // Registration error of this frame, expressed in its own S.
    Rng rr(DeriveSeed(reg_seed, static_cast<uint64_t>(f)));
    Eigen::Vector3d w, t;
    for (int k = 0; k < 3; ++k) w[k] = rr.Normal(0, options.registration_sigma_rad);
    for (int k = 0; k < 3; ++k) t[k] = rr.Normal(0, options.registration_sigma_m);
    Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
    if (w.norm() > 0) E.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    E.translation() = t;
    believed[f] = X_AS_frames[f] * E;
  });
  ScanCloud cloud;
  cloud.X_AS = X_AS_ref;
  const Eigen::Isometry3d X_SrefA = X_AS_ref.inverse();
  for (size_t f = 0; f < nf; ++f) {
    cloud.X_AS_frames_true.push_back(X_AS_frames[f]);
    cloud.X_AS_frames_believed.push_back(believed[f]);
    cloud.frame_working_distance_m.push_back(results[f].working_distance);
    Append(&cloud, results[f], static_cast<uint16_t>(f), X_SrefA * believed[f], X_SrefA * X_AS_frames[f], false);
  }
  return cloud;
}

}  // namespace preflight
