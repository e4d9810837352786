#include "scenarios/dataset.h"

#include <openssl/evp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "assets/a320.h"
#include "inspect/image/walkaround.h"
#include "render/ray/aircraft_scan.h"
#include "render/ray/cloud_io.h"
#include "scenarios/coco_rle.h"
#include "scenarios/json_util.h"
#include "scenarios/scan_report.h"
#include "scenarios/scan_world.h"
#include "scenarios/sweep.h"
#include "scenarios/view.h"
#include "scenarios/walkaround.h"
#include "scenarios/world.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/parallel.h"
#include "sim/pointing.h"
#include "sim/resume.h"
#include "sim/rng.h"
#include "sim/version.h"

namespace preflight {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;
constexpr double kDeg = M_PI / 180.0;
constexpr int kMaxRandomViews = 100;
constexpr const char* kManifestFormat = "preflight-dataset-manifest/1";
constexpr const char* kSampleFormat = "preflight-dataset-sample/1";

double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

std::string SampleName(int64_t k) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "case-%06lld", static_cast<long long>(k));
  return buf;
}

std::string DumpJson(const ordered_json& j, int indent) {
  return j.dump(indent, ' ', false, ordered_json::error_handler_t::replace) + "\n";
}

// --- options --------------------------------------------------------------------------------

struct Views {
  bool acquisition = false, catalog = false;
  int random = 0;
  std::string canonical;  // "acquisition,catalog,random=3" in that order
};

Views ParseViews(const std::string& text) {
  Views v;
  const std::string valid = "valid: a comma-separated list of acquisition, catalog, random=N with N 1 .. " +
                            std::to_string(kMaxRandomViews);
  std::stringstream ss(text);
  std::string tok;
  bool any = false;
  std::set<std::string> seen;
  while (std::getline(ss, tok, ',')) {
    any = true;
    const std::string kind = tok.rfind("random=", 0) == 0 ? "random" : tok;
    if (!seen.insert(kind).second)
      throw InputError("--views '" + text + "': '" + kind + "' given twice (" + valid + ", each once)");
    if (tok == "acquisition") {
      v.acquisition = true;
    } else if (tok == "catalog") {
      v.catalog = true;
    } else if (tok.rfind("random=", 0) == 0) {
      const std::string n = tok.substr(7);
      if (n.empty() || n.size() > 3 || n.find_first_not_of("0123456789") != std::string::npos || std::stoi(n) < 1 ||
          std::stoi(n) > kMaxRandomViews)
        throw InputError("--views '" + text + "': '" + tok + "' (" + valid + ")");
      v.random = std::stoi(n);
    } else {
      throw InputError("--views '" + text + "': unknown view '" + tok + "' (" + valid + ")");
    }
  }
  if (!any || (!v.acquisition && !v.catalog && v.random == 0))
    throw InputError("--views '" + text + "' names no view (" + valid + ")");
  std::vector<std::string> parts;
  if (v.acquisition) parts.push_back("acquisition");
  if (v.catalog) parts.push_back("catalog");
  if (v.random) parts.push_back("random=" + std::to_string(v.random));
  for (const auto& p : parts) v.canonical += (v.canonical.empty() ? "" : ",") + p;
  return v;
}

std::string FormatFraction(double f) {
  std::ostringstream s;
  s << f;
  return s.str();
}

// The dataset's identity apart from --shard: what instances.json and the manifest describe.
struct DatasetSpec {
  std::string file_name;  // the sweep's file name (not the path as typed)
  std::string source_hash;
  uint64_t sweep_seed = 0;
  int64_t samples = 1;  // per grid point (--count)
  int64_t total = 0;    // grid points x samples
  Views views;
  bool clouds = false;
  std::string image_format = "png";
  std::optional<double> positives;
  bool polygons = false;

  ordered_json Json() const {
    ordered_json j;
    j["file"] = file_name;
    j["source_hash"] = source_hash;
    j["sweep_seed"] = sweep_seed;
    j["samples_per_point"] = samples;
    j["total_samples"] = total;
    j["views"] = views.canonical;
    j["clouds"] = clouds;
    j["image_format"] = image_format;
    j["positives"] = positives ? ordered_json(*positives) : ordered_json(nullptr);
    j["polygons"] = polygons;
    return j;
  }
  // The command line that makes this dataset (without --out, --jobs, --shard).
  std::string Command() const {
    std::string c = "preflight dataset " + file_name + " --count " + std::to_string(samples) + " --views " +
                    views.canonical + " --image-format " + image_format;
    if (positives) c += " --positives " + FormatFraction(*positives);
    if (clouds) c += " --clouds";
    if (polygons) c += " --polygons";
    return c;
  }
};

// --- what a sample renders ----------------------------------------------------------------

struct ItemRef {
  std::string checkpoint, item;
};

std::vector<ItemRef> ItemRefs(const CaseRecord& record, const Catalog& catalog) {
  std::vector<ItemRef> out;
  for (auto& [cp, item] : DatasetItems(record, catalog)) out.push_back({cp, item});
  return out;
}

std::vector<std::string> ItemIds(const std::vector<ItemRef>& refs) {
  std::vector<std::string> ids;
  for (const ItemRef& r : refs) ids.push_back(r.item);
  return ids;
}

bool IntegerParam(const StateParamSpec& p) { return !p.choices.empty() || p.key == "blade_index"; }

struct ViewRequest {
  ItemRef ref;
  std::string kind;  // "acquisition", "catalog", "random-K"
  PtzState desired;
};

std::vector<ViewRequest> PlanViews(const CaseRecord& rec, const Catalog& believed, const PtzCameraConfig& cam,
                                   const std::vector<ItemRef>& items, const Views& views) {
  std::vector<ViewRequest> out;
  const ResolvedWorld& world = rec.world;
  for (const ItemRef& r : items) {
    const CatalogItem& item = believed.Item(r.item);
    const Eigen::Isometry3d X_AR = BelievedPoseOf(FindStation(world, r.checkpoint));
    auto point = [&](double zoom) { return BlindPoint(cam, X_AR, item.p_AI, WorldZoom(world, cam, zoom)); };
    if (views.acquisition) out.push_back({r, "acquisition", point(AcquisitionOptions{}.wide_zoom)});
    if (views.catalog) out.push_back({r, "catalog", point(item.zoom)});
    for (int k = 0; k < views.random; ++k) {
      Rng rng(DeriveSeed(rec.seed, "dataset.random/" + r.checkpoint + "/" + r.item + "/" + std::to_string(k)));
      PtzState d = point(rng.Uniform(1.0, world.camera.max_zoom));
      const CameraIntrinsics& K = cam.IntrinsicsAt(d.zoom);
      const double vfov = 2 * std::atan(0.5 * K.height / K.fy);
      d.pan += rng.Uniform(-0.4, 0.4) * K.HfovRad();
      d.tilt += rng.Uniform(-0.4, 0.4) * vfov;
      out.push_back({r, "random-" + std::to_string(k), d});
    }
  }
  return out;
}

// --- encoding --------------------------------------------------------------------------------

std::string Encode(const cv::Mat& m, const std::string& ext, const std::vector<int>& params = {}) {
  std::vector<uchar> buf;
  if (!cv::imencode(ext, m, buf, params)) throw RuntimeFailure("cannot encode a " + ext + " image");
  return std::string(buf.begin(), buf.end());
}

ordered_json StateJson(const ItemState& s) {
  ordered_json p = ordered_json::object();
  for (const auto& [k, v] : s.params) p[k] = v;
  return p;
}

ordered_json CameraJson(const ViewPlan& plan) {
  ordered_json j;
  ordered_json kj = ordered_json::array();
  const Eigen::Matrix3d Km = plan.K.K();
  for (int r = 0; r < 3; ++r) kj.push_back({Km(r, 0), Km(r, 1), Km(r, 2)});
  j["K"] = kj;
  j["distortion"] = {{"k1", plan.K.k1}, {"k2", plan.K.k2}, {"p1", plan.K.p1}, {"p2", plan.K.p2}, {"k3", plan.K.k3}};
  j["zoom"] = plan.command.state.zoom;
  j["pan_deg"] = plan.desired.pan / kDeg;
  j["tilt_deg"] = plan.desired.tilt / kDeg;
  j["achieved_pan_deg"] = plan.command.state.pan / kDeg;
  j["achieved_tilt_deg"] = plan.command.state.tilt / kDeg;
  j["reachable"] = plan.command.reachable;
  j["X_AC_true"] = Matrix4RowMajor(plan.X_AC_true);
  j["X_AC_believed"] = Matrix4RowMajor(plan.X_AC_believed);
  j["effects_seed"] = plan.effects_seed;
  return j;
}

struct FileEntry {
  std::string path, sha256;
  uint64_t size = 0;
};

ordered_json FilesJson(const std::vector<FileEntry>& files) {
  ordered_json a = ordered_json::array();
  for (const FileEntry& f : files) a.push_back({{"path", f.path}, {"sha256", f.sha256}, {"size", f.size}});
  return a;
}

std::vector<FileEntry> FilesFromJson(const nlohmann::json& a) {
  std::vector<FileEntry> out;
  for (const auto& f : a) out.push_back({f.at("path").get<std::string>(), f.at("sha256").get<std::string>(),
                                         f.at("size").get<uint64_t>()});
  return out;
}

// Stage timings of the run (ms, summed over workers).
struct Timings {
  std::mutex mu;
  double build = 0, render = 0, effects = 0, encode = 0, rle = 0, write = 0, scan = 0;
  int64_t frames = 0;
  void Add(double b, double r, double e, double en, double rl, double w, double s, int64_t f) {
    std::lock_guard<std::mutex> lock(mu);
    build += b, render += r, effects += e, encode += en, rle += rl, write += w, scan += s, frames += f;
  }
};

// Writes `bytes` into the staging folder and records its entry.
class SampleWriter {
 public:
  SampleWriter(StagedDir* dir, double* write_ms) : dir_(dir), write_ms_(write_ms) {}
  void Put(const std::string& rel, const std::string& bytes) {
    const auto t0 = Clock::now();
    dir_->Write(rel, bytes);
    files_.push_back({rel, Sha256Hex(bytes), bytes.size()});
    journal_.emplace_back(rel, Hex64(HashBytes(bytes)));
    *write_ms_ += MsSince(t0);
  }
  std::vector<FileEntry> files_;
  std::vector<std::pair<std::string, std::string>> journal_;

 private:
  StagedDir* dir_;
  double* write_ms_;
};

// One worker's renderer and scanner, kept across its samples.
struct Worker {
  std::unique_ptr<ViewRenderer> views;
  ItemStates scan_items;
  A320Params scan_params;
  std::unique_ptr<AircraftScanner> scanner;
};

// Renders, labels and writes sample k; returns its files (sorted by path).
std::vector<FileEntry> MakeSample(const Sweep& sw, const DatasetSpec& spec, int64_t k, StagedDir* dir, Worker* w,
                                  Timings* timings, std::vector<std::pair<std::string, std::string>>* journal) {
  const std::string name = SampleName(k);
  CaseRecord rec = SampleCase(sw, k);
  const Catalog believed = WorldBelievedCatalog(rec.world, rec.seed);
  const std::vector<ItemRef> items = ItemRefs(rec, believed);
  if (spec.positives) ApplyPositives(&rec, ItemIds(items), *spec.positives);
  const std::string case_text = CaseToJson(rec);
  const PtzCameraConfig cam = WorldPtzCamera(rec.world);
  const std::vector<ViewRequest> requests = PlanViews(rec, believed, cam, items, spec.views);
  double build_ms = 0, render_ms = 0, effects_ms = 0, encode_ms = 0, rle_ms = 0, write_ms = 0, scan_ms = 0;
  SampleWriter out(dir, &write_ms);

  ordered_json sample;
  sample["format"] = kSampleFormat;
  sample["sample_index"] = k;
  sample["seed"] = rec.seed;
  sample["case_hash"] = CaseHash(rec);
  sample["case_file"] = "cases/" + name + ".json";
  ordered_json item_list = ordered_json::array();
  {
    std::set<std::string> seen;
    for (const ItemRef& r : items) {
      if (!seen.insert(r.item).second) continue;
      const ItemType t = rec.world.item_types.at(r.item);
      const ItemState& st = rec.world.items.at(r.item);
      item_list.push_back({{"item_id", r.item}, {"type", ToString(t)}, {"state", st.name},
                           {"irregular", !IsRegular(t, st)}});
    }
  }
  sample["items"] = item_list;

  ordered_json images = ordered_json::array();
  if (!requests.empty()) {
    if (!w->views) w->views = std::make_unique<ViewRenderer>(RasterOptions{});
    auto t0 = Clock::now();
    w->views->SetCase(rec);
    build_ms += MsSince(t0);
    const Aircraft& ac = w->views->aircraft();
    const Model& env = w->views->rasterizer().EnvironmentModel();
    ordered_json ids = ordered_json::array();
    for (size_t i = 0; i < ac.model.parts.size(); ++i)
      ids.push_back({{"id", i + 1}, {"part", ac.model.parts[i].name}, {"item_id", ac.model.parts[i].item_id}});
    for (size_t i = 0; i < env.parts.size(); ++i)
      ids.push_back({{"id", kClutterInstanceIdBase + i}, {"part", env.parts[i].name}, {"item_id", ""}});
    ids.push_back({{"id", kGroundInstanceId}, {"part", "ground"}, {"item_id", ""}});
    sample["instance_ids"] = ids;
    sample["instance_id_nothing"] = 0;

    for (const ViewRequest& vr : requests) {
      const ViewPlan plan = PlanView(rec, cam, vr.ref.checkpoint, "dataset/" + vr.ref.item + "/" + vr.kind, vr.desired);
      t0 = Clock::now();
      const RenderedView rv = w->views->Render(plan);
      render_ms += MsSince(t0) - rv.effects_ms;
      effects_ms += rv.effects_ms;
      const RasterFrame& f = rv.frame;
      const std::string base = name + "_" + vr.ref.checkpoint + "_" + vr.ref.item + "_" + vr.kind;
      const std::string img_rel = "images/" + base + "." + spec.image_format;
      const std::string inst_rel = "instance/" + base + ".png";
      const std::string depth_rel = "depth/" + base + ".tiff";

      t0 = Clock::now();
      cv::Mat rgb(rv.photo.height, rv.photo.width, CV_8UC3, const_cast<uint8_t*>(rv.photo.data.data())), bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      const std::string img = spec.image_format == "jpg" ? Encode(bgr, ".jpg", {cv::IMWRITE_JPEG_QUALITY, 95})
                                                         : Encode(bgr, ".png");
      const cv::Mat inst(f.height, f.width, CV_16UC1, const_cast<uint16_t*>(f.instance.data()));
      const std::string inst_png = Encode(inst, ".png");
      const std::string depth = EncodeFloatTiff(f.width, f.height, f.depth);
      encode_ms += MsSince(t0);
      out.Put(img_rel, img);
      out.Put(inst_rel, inst_png);
      out.Put(depth_rel, depth);

      // Masks: one per visible catalog item, the union of its parts' instance ids.
      t0 = Clock::now();
      std::vector<int> lut(65536, -1);
      std::map<std::string, int> mask_of;
      for (const VisibleObject& o : f.items) {
        const std::string id = o.item_id.empty() ? o.name : o.item_id;
        if (!rec.world.item_types.count(id) || mask_of.count(id)) continue;
        const int j = static_cast<int>(mask_of.size());
        mask_of[id] = j;
      }
      for (size_t i = 0; i < ac.model.parts.size(); ++i) {
        const auto it = mask_of.find(ac.model.parts[i].item_id);
        if (it != mask_of.end()) lut[i + 1] = it->second;
      }
      const std::vector<CocoRle> masks =
          EncodeLabelMasks(f.instance.data(), f.width, f.height, lut, static_cast<int>(mask_of.size()));
      ordered_json anns = ordered_json::array();
      for (const VisibleObject& o : f.items) {
        const std::string id = o.item_id.empty() ? o.name : o.item_id;
        const auto mj = mask_of.find(id);
        if (mj == mask_of.end()) continue;
        const CocoRle& m = masks[mj->second];
        if (m.Area() == 0) continue;
        const ItemType t = rec.world.item_types.at(id);
        const ItemState& st = rec.world.items.at(id);
        const CatalogItem& ci = ac.catalog.Item(id);
        const auto bb = m.Bbox();
        ordered_json a;
        a["category_id"] = static_cast<int>(t) + 1;
        ordered_json rle_json = {{"size", {m.height, m.width}}, {"counts", RleToString(m.counts)}};
        if (spec.polygons) {
          ordered_json polys = ordered_json::array();
          for (const auto& p : MaskPolygons(DecodeMask(m), m.width, m.height)) polys.push_back(p);
          a["segmentation"] = polys;
        } else {
          a["segmentation"] = rle_json;
        }
        a["area"] = m.Area();
        a["bbox"] = {bb[0], bb[1], bb[2], bb[3]};
        a["iscrowd"] = 0;
        ordered_json at;
        at["item_id"] = id;
        at["state"] = st.name;
        at["state_params"] = StateJson(st);
        at["irregular"] = !IsRegular(t, st);
        ordered_json vs = ordered_json::array();
        for (Verification v : ci.verifications)
          vs.push_back({{"type", ToString(v)}, {"irregular", TruthIrregular(t, st, v)}});
        at["verifications"] = vs;
        at["occluded_fraction"] = o.occluded_fraction;
        at["cut_by_border"] = o.cut_by_border;
        at["pointed_at"] = id == vr.ref.item;
        if (spec.polygons) at["rle"] = rle_json;
        a["attributes"] = at;
        anns.push_back(std::move(a));
      }
      rle_ms += MsSince(t0);

      ordered_json im;
      im["file_name"] = img_rel;
      im["width"] = f.width;
      im["height"] = f.height;
      im["instance_file"] = inst_rel;
      im["depth_file"] = depth_rel;
      im["sample_index"] = k;
      im["checkpoint"] = vr.ref.checkpoint;
      im["item"] = vr.ref.item;
      im["view"] = vr.kind;
      im["camera"] = CameraJson(plan);
      im["annotations"] = anns;
      images.push_back(std::move(im));
    }
  }
  sample["images"] = images;

  ordered_json clouds = ordered_json::array();
  const std::vector<WorldScanTarget> targets = spec.clouds ? WorldScanTargets(rec.world) : std::vector<WorldScanTarget>{};
  if (!targets.empty()) {
    const auto t0 = Clock::now();
    const A320Params params = WorldA320Params(rec.world);
    if (!w->scanner || w->scan_items != rec.world.items || w->scan_params.height_offset != params.height_offset ||
        w->scan_params.tessellation != params.tessellation) {
      w->scanner.reset();
      const Aircraft ac = BuildA320(params, rec.world.items);
      w->scanner = std::make_unique<AircraftScanner>(ac);
      w->scan_items = rec.world.items;
      w->scan_params = params;
    }
    for (const WorldScanTarget& target : targets) {
      const ScanPlan plan = PlanScan(rec.world, rec.seed, target);
      const ScanResult scan = w->scanner->Scan(plan.request);
      const std::string base = "clouds/" + name + "_" + target.id;
      out.Put(base + ".pcd", EncodePcd(scan.cloud, /*with_labels=*/true));
      out.Put(base + ".ply", EncodePly(scan.cloud, /*with_labels=*/true));
      out.Put(base + ".json", ScanRecordJson(rec, plan, scan, spec.file_name));
      ordered_json defects = ordered_json::array();
      for (const ScanDefectRecord& d : scan.metadata.defects)
        defects.push_back({{"label", d.id}, {"type", d.type}, {"is_defect", d.is_defect}, {"points", d.points},
                           {"depth_mm", d.depth_m * 1e3}, {"size_x_mm", d.size_x_m * 1e3},
                           {"size_y_mm", d.size_y_m * 1e3}, {"p_A", {d.p_A.x(), d.p_A.y(), d.p_A.z()}}});
      clouds.push_back({{"target", target.id}, {"pcd", base + ".pcd"}, {"ply", base + ".ply"},
                        {"scan", base + ".json"}, {"points", scan.cloud.size()}, {"defects", defects}});
    }
    scan_ms += MsSince(t0);
  }
  sample["clouds"] = clouds;

  out.Put("cases/" + name + ".json", case_text);
  out.Put("samples/" + name + ".json", DumpJson(sample, 1));
  timings->Add(build_ms, render_ms, effects_ms, encode_ms, rle_ms, write_ms, scan_ms,
               static_cast<int64_t>(requests.size()));
  std::vector<FileEntry> files = std::move(out.files_);
  std::sort(files.begin(), files.end(), [](const FileEntry& a, const FileEntry& b) { return a.path < b.path; });
  *journal = std::move(out.journal_);
  return files;
}

// --- assembly: instances.json and manifest.json from samples/ and cases/ ------------------------

struct SampleFiles {
  int64_t k = 0;
  std::vector<FileEntry> files;
};

// Writes annotations/instances.json and manifest.json into `dir` from the samples (sorted by k).
// The bytes depend only on the samples' files and `spec`: a merge of shards gives the unsharded
// run's bytes. Returns the report.
DatasetReport Assemble(StagedDir& dir, const DatasetSpec& spec, const std::string& shard_text,
                       std::vector<SampleFiles> samples) {
  std::sort(samples.begin(), samples.end(), [](const SampleFiles& a, const SampleFiles& b) { return a.k < b.k; });
  ordered_json coco;
  coco["info"] = {{"description", "preflight synthetic dataset: " + spec.Command()},
                  {"version", VersionString()},
                  {"contributor", "preflight"},
                  {"url", ""}};
  coco["licenses"] = ordered_json::array({{{"id", 1}, {"name", "synthetic images generated by preflight"}, {"url", ""}}});
  ordered_json images = ordered_json::array(), annotations = ordered_json::array();
  ordered_json sample_index = ordered_json::array(), cloud_index = ordered_json::array();
  // type -> (items, irregular, state -> count)
  struct Count {
    int64_t items = 0, irregular = 0;
    std::map<std::string, int64_t> states;
  };
  std::map<std::string, Count> achieved;
  std::map<int, int64_t> per_category;
  int64_t image_id = 0, ann_id = 0, cloud_count = 0;
  std::vector<FileEntry> all_files;
  for (const SampleFiles& s : samples) {
    const std::string name = SampleName(s.k);
    const nlohmann::ordered_json j = nlohmann::ordered_json::parse(ReadFile(dir.Path("samples/" + name + ".json")));
    sample_index.push_back({{"sample_index", s.k},
                            {"seed", j.at("seed")},
                            {"case_hash", j.at("case_hash")},
                            {"case_file", j.at("case_file")},
                            {"sample_file", "samples/" + name + ".json"}});
    for (const auto& it : j.at("items")) {
      Count& c = achieved[it.at("type").get<std::string>()];
      ++c.items;
      c.irregular += it.at("irregular").get<bool>();
      ++c.states[it.at("state").get<std::string>()];
    }
    for (const auto& im : j.at("images")) {
      ordered_json e;
      e["id"] = ++image_id;
      e["file_name"] = im.at("file_name");
      e["width"] = im.at("width");
      e["height"] = im.at("height");
      e["license"] = 1;
      for (const char* key : {"instance_file", "depth_file", "sample_index", "checkpoint", "item", "view", "camera"})
        e[key] = im.at(key);
      for (const auto& a : im.at("annotations")) {
        ordered_json an;
        an["id"] = ++ann_id;
        an["image_id"] = image_id;
        for (const char* key : {"category_id", "segmentation", "area", "bbox", "iscrowd", "attributes"}) an[key] = a.at(key);
        ++per_category[a.at("category_id").get<int>()];
        annotations.push_back(std::move(an));
      }
      images.push_back(std::move(e));
    }
    for (const auto& c : j.at("clouds")) {
      ordered_json e = c;
      e["sample_index"] = s.k;
      cloud_index.push_back(std::move(e));
      ++cloud_count;
    }
    all_files.insert(all_files.end(), s.files.begin(), s.files.end());
  }
  coco["images"] = images;
  coco["annotations"] = annotations;
  ordered_json cats = ordered_json::array();
  for (ItemType t : AllItemTypes()) {
    ordered_json states = ordered_json::array(), irregular = ordered_json::array();
    for (const StateSpec& s : StatesOf(t)) (s.regular ? states : irregular).push_back(s.name);
    cats.push_back({{"id", static_cast<int>(t) + 1},
                    {"name", ToString(t)},
                    {"supercategory", "aircraft_item"},
                    {"regular_states", states},
                    {"irregular_states", irregular}});
  }
  coco["categories"] = cats;
  const std::string instances = coco.dump(-1, ' ', false, ordered_json::error_handler_t::replace) + "\n";
  dir.Write("annotations/instances.json", instances);
  all_files.push_back({"annotations/instances.json", Sha256Hex(instances), instances.size()});
  std::sort(all_files.begin(), all_files.end(), [](const FileEntry& a, const FileEntry& b) { return a.path < b.path; });

  ordered_json man;
  man["format"] = kManifestFormat;
  man["preflight_version"] = VersionString();
  ordered_json deps = ordered_json::object();
  for (const auto& [n, v] : DependencyVersions()) deps[n] = v;
  man["dependencies"] = deps;
  man["command"] = spec.Command();
  man["dataset"] = spec.Json();
  if (shard_text != "0/1") man["shard"] = shard_text;
  man["counts"] = {{"samples", samples.size()}, {"images", image_id}, {"annotations", ann_id}, {"clouds", cloud_count}};
  ordered_json pc = ordered_json::object();
  for (const auto& [cat, n] : per_category) pc[ToString(static_cast<ItemType>(cat - 1))] = n;
  man["annotations_per_category"] = pc;
  ordered_json pos = ordered_json::object();
  for (const auto& [type, c] : achieved) {
    ordered_json st = ordered_json::object();
    for (const auto& [s, n] : c.states) st[s] = n;
    pos[type] = {{"items", c.items},
                 {"irregular", c.irregular},
                 {"fraction", c.items ? static_cast<double>(c.irregular) / static_cast<double>(c.items) : 0.0},
                 {"states", st}};
  }
  man["positives"] = {{"requested", spec.positives ? ordered_json(*spec.positives) : ordered_json(nullptr)},
                      {"achieved", pos}};
  man["samples"] = sample_index;
  man["clouds"] = cloud_index;
  man["files"] = FilesJson(all_files);
  dir.Write("manifest.json", DumpJson(man, 1));

  DatasetReport r;
  r.samples = static_cast<int64_t>(samples.size());
  r.images = image_id;
  r.annotations = ann_id;
  r.clouds = cloud_count;
  std::ostringstream s;
  s << "; positives" << (spec.positives ? " (requested " + FormatFraction(*spec.positives) + ")" : std::string()) << ":";
  for (const auto& [type, c] : achieved) {
    s << "\n  " << type << ": " << c.irregular << " of " << c.items << " irregular (";
    bool first = true;
    for (const auto& [st, n] : c.states) s << (first ? "" : ", ") << st << " " << n, first = false;
    s << ")";
  }
  r.summary = s.str();
  return r;
}

DatasetSpec SpecFromJson(const nlohmann::json& j, const std::string& where) {
  try {
    DatasetSpec s;
    s.file_name = j.at("file").get<std::string>();
    s.source_hash = j.at("source_hash").get<std::string>();
    s.sweep_seed = j.at("sweep_seed").get<uint64_t>();
    s.samples = j.at("samples_per_point").get<int64_t>();
    s.total = j.at("total_samples").get<int64_t>();
    s.views = ParseViews(j.at("views").get<std::string>());
    s.clouds = j.at("clouds").get<bool>();
    s.image_format = j.at("image_format").get<std::string>();
    if (!j.at("positives").is_null()) s.positives = j.at("positives").get<double>();
    s.polygons = j.at("polygons").get<bool>();
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": dataset: " + e.what());
  }
}

}  // namespace

std::vector<std::pair<std::string, std::string>> DatasetItems(const CaseRecord& record, const Catalog& catalog) {
  std::set<std::string> in_world;
  for (const Station& s : record.world.stations) in_world.insert(s.id);
  std::vector<std::pair<std::string, std::string>> out;
  for (const Checkpoint& cp : catalog.checkpoints) {
    if (!in_world.count(cp.id)) continue;
    for (const std::string& id : cp.items) {
      const CatalogItem* it = catalog.FindItem(id);
      if (it && it->strategy != Strategy::kCloud) out.emplace_back(cp.id, id);
    }
  }
  return out;
}

void ApplyPositives(CaseRecord* c, const std::vector<std::string>& item_ids, double f) {
  const std::set<std::string> ids(item_ids.begin(), item_ids.end());
  for (const std::string& id : ids) {
    const ItemType type = c->world.item_types.at(id);
    std::vector<const StateSpec*> irregular;
    for (const StateSpec& s : StatesOf(type))
      if (!s.regular) irregular.push_back(&s);
    Rng rng(DeriveSeed(c->seed, "dataset.positives/" + id));
    const double u = rng.Uniform();
    ItemState st;
    if (!irregular.empty() && u < f) {
      const StateSpec& s = *irregular[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(irregular.size()) - 1))];
      std::map<std::string, double> params;
      for (const StateParamSpec& p : s.params)
        params[p.key] = IntegerParam(p) ? static_cast<double>(rng.UniformInt(static_cast<int64_t>(p.min_value),
                                                                              static_cast<int64_t>(p.max_value)))
                                        : rng.Uniform(p.min_value, p.max_value);
      st = MakeItemState(type, s.name, params);
    } else {
      st = NominalState(type);
    }
    c->world.items[id] = st;
    SampledValue v;
    v.path = "dataset.positives." + id;
    v.is_text = true;
    v.text = st.ToString();
    c->sampled.push_back(v);
  }
}

std::string Sha256Hex(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr) != 1)
    throw RuntimeFailure("OpenSSL SHA-256 failed");
  static const char* hex = "0123456789abcdef";
  std::string s(2 * n, '0');
  for (unsigned int i = 0; i < n; ++i) s[2 * i] = hex[md[i] >> 4], s[2 * i + 1] = hex[md[i] & 15];
  return s;
}

std::vector<std::vector<double>> MaskPolygons(const std::vector<uint8_t>& mask, int width, int height) {
  cv::Mat m(height, width, CV_8U, const_cast<uint8_t*>(mask.data()));
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(m.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  std::vector<std::vector<double>> out;
  for (const auto& c : contours) {
    if (c.size() < 3) continue;
    std::vector<double> p;
    for (const cv::Point& q : c) p.push_back(q.x), p.push_back(q.y);
    out.push_back(std::move(p));
  }
  return out;
}

void CheckDatasetOptions(const DatasetOptions& o) {
  if (o.jobs < 1 || o.jobs > 256) throw InputError("--jobs " + std::to_string(o.jobs) + ": expected 1 .. 256");
  if (o.image_format != "png" && o.image_format != "jpg")
    throw InputError("--image-format '" + o.image_format + "' (valid: png, jpg)");
  if (o.positives && !(*o.positives >= 0 && *o.positives <= 1))
    throw InputError("--positives " + FormatFraction(*o.positives) + " is out of range (valid: 0 .. 1)");
  ParseViews(o.views);
}

DatasetReport WriteDataset(const DatasetOptions& o) {
  if (o.out_dir.empty()) throw InputError("--out: an output folder is required");
  CheckDatasetOptions(o);
  DatasetSpec spec;
  spec.views = ParseViews(o.views);
  spec.clouds = o.clouds;
  spec.image_format = o.image_format;
  spec.positives = o.positives;
  spec.polygons = o.polygons;
  const Shard shard = Shard::Parse(o.shard);
  const Sweep sw = LoadSweep(o.file, o.count);
  spec.file_name = fs::path(sw.file).filename().string();
  spec.source_hash = CombinedSourceHash(sw.sources);
  spec.sweep_seed = sw.seed;
  spec.samples = sw.samples;
  spec.total = sw.Count();
  const std::vector<int64_t> ks = ShardIndices(spec.total, shard);
  const std::string shard_text = std::to_string(shard.index) + "/" + std::to_string(shard.count);
  {
    // A dataset of nothing is a typing error: the first sample must have views or scans.
    const CaseRecord c0 = SampleCase(sw, 0);
    const bool views = !DatasetItems(c0, WorldBelievedCatalog(c0.world, c0.seed)).empty();
    const bool scans = o.clouds && !WorldScanTargets(c0.world).empty();
    if (!views && !scans)
      throw InputError("'" + o.file + "': sample 0 has no checkpoint with image items" +
                       std::string(o.clouds ? " and no scanner.targets" : "") +
                       " (valid: robot.checkpoints: [P3] or others, or --clouds with scanner.targets)");
  }

  ordered_json id = spec.Json();
  id["file"] = sw.file;  // as typed, like sweep and sample
  id["shard"] = shard_text;
  ResumableDir dir(o.out_dir, CommandIdentity{"dataset", id.dump()}, o.overwrite);
  std::vector<SampleFiles> done(ks.size());
  std::vector<size_t> todo;
  int64_t resumed = 0;
  for (size_t i = 0; i < ks.size(); ++i) {
    done[i].k = ks[i];
    const auto it = dir.finished().find(SampleName(ks[i]));
    bool ok = it != dir.finished().end();
    if (ok) {
      try {
        done[i].files = FilesFromJson(nlohmann::json::parse(it->second));
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (ok)
      ++resumed;
    else
      todo.push_back(i);
  }
  ProgressMeter progress("dataset", static_cast<int64_t>(ks.size()), resumed, dir.out(), o.force);
  Timings timings;
  const auto t_run = Clock::now();
  ParallelWorkers(todo.size(), o.jobs, [&](const std::function<size_t()>& claim) {
    Worker w;
    for (size_t t = claim(); t < todo.size(); t = claim()) {
      const size_t i = todo[t];
      std::vector<std::pair<std::string, std::string>> journal;
      done[i].files = MakeSample(sw, spec, ks[i], &dir.dir(), &w, &timings, &journal);
      const uint64_t bytes = dir.FinishCase(SampleName(ks[i]), journal, FilesJson(done[i].files).dump());
      progress.Done(bytes);
    }
  });
  const double run_s = MsSince(t_run) / 1e3;
  const auto t_asm = Clock::now();
  DatasetReport r = Assemble(dir.dir(), spec, shard_text, std::move(done));
  const double assemble_ms = MsSince(t_asm);
  dir.Commit();
  std::string head = "wrote " + std::to_string(r.images) + " images, " + std::to_string(r.annotations) +
                     " annotations" + (spec.clouds ? ", " + std::to_string(r.clouds) + " clouds" : std::string()) +
                     " of " + std::to_string(r.samples) + " samples (shard " + shard_text + ", " +
                     std::to_string(resumed) + " resumed) to " + o.out_dir;
  r.summary = head + r.summary;
  if (o.timings && timings.frames > 0) {
    const double n = static_cast<double>(timings.frames);
    char buf[512];
    std::snprintf(buf, sizeof(buf),
                  "\ntimings: %lld frames in %.2f s = %.2f frames/s (%d jobs); per frame (summed over workers): "
                  "model %.1f ms, render %.1f ms, effects %.1f ms, encode %.1f ms, rle %.1f ms, write+sha256 %.1f ms; "
                  "scans %.1f ms in all; assembly %.1f ms",
                  static_cast<long long>(timings.frames), run_s, n / run_s, o.jobs, timings.build / n,
                  timings.render / n, timings.effects / n, timings.encode / n, timings.rle / n, timings.write / n,
                  timings.scan, assemble_ms);
    r.summary += buf;
  }
  return r;
}

DatasetReport MergeDatasets(const std::vector<std::string>& inputs, const std::string& out_dir, bool overwrite) {
  if (inputs.empty()) throw InputError("dataset merge: no input folder (valid: DIR... --out DIR)");
  if (out_dir.empty()) throw InputError("--out: an output folder is required");
  std::optional<DatasetSpec> spec;
  std::string spec_text;
  std::map<int64_t, std::pair<size_t, SampleFiles>> samples;  // k -> (input, files)
  for (size_t i = 0; i < inputs.size(); ++i) {
    const fs::path in(inputs[i]);
    const fs::path mpath = in / "manifest.json";
    std::error_code ec;
    if (!fs::is_regular_file(mpath, ec))
      throw InputError("'" + inputs[i] + "' is not a dataset (no manifest.json; valid: folders written by preflight dataset)");
    nlohmann::json m;
    try {
      m = nlohmann::json::parse(ReadFile(mpath));
    } catch (const nlohmann::json::exception& e) {
      throw InputError(mpath.string() + ": " + e.what());
    }
    if (m.value("format", "") != kManifestFormat)
      throw InputError(mpath.string() + ": format is not " + std::string(kManifestFormat));
    const DatasetSpec s = SpecFromJson(m.at("dataset"), mpath.string());
    const std::string text = ordered_json(s.Json()).dump();
    if (!spec) {
      spec = s, spec_text = text;
    } else if (text != spec_text) {
      throw InputError(mpath.string() + ": another dataset (" + s.Command() + ") than '" + inputs[0] + "' (" +
                       spec->Command() + "); valid: shards of one command");
    }
    if (m.at("preflight_version").get<std::string>() != VersionString())
      throw InputError(mpath.string() + ": written by preflight " + m.at("preflight_version").get<std::string>() +
                       ", this is " + VersionString() + " (valid: shards written by this build)");
    std::map<std::string, FileEntry> files;
    for (const FileEntry& f : FilesFromJson(m.at("files"))) {
      const fs::path p = in / f.path;
      if (!fs::is_regular_file(p, ec) || fs::file_size(p, ec) != f.size || Sha256Hex(ReadFile(p)) != f.sha256)
        throw InputError("'" + p.string() + "' does not match its manifest entry (sha256 " + f.sha256 + ", " +
                         std::to_string(f.size) + " bytes): the shard is damaged");
      files[f.path] = f;
    }
    for (const auto& e : m.at("samples")) {
      const int64_t k = e.at("sample_index").get<int64_t>();
      if (samples.count(k))
        throw InputError("sample " + std::to_string(k) + " is in both '" + inputs[samples[k].first] + "' and '" +
                         inputs[i] + "' (valid: disjoint shards)");
      SampleFiles sf;
      sf.k = k;
      const std::string name = SampleName(k);
      const nlohmann::json sj = nlohmann::json::parse(ReadFile(in / "samples" / (name + ".json")));
      std::set<std::string> mine = {"samples/" + name + ".json", "cases/" + name + ".json"};
      for (const auto& im : sj.at("images"))
        for (const char* key : {"file_name", "instance_file", "depth_file"}) mine.insert(im.at(key).get<std::string>());
      for (const auto& c : sj.at("clouds"))
        for (const char* key : {"pcd", "ply", "scan"}) mine.insert(c.at(key).get<std::string>());
      for (const std::string& rel : mine) {
        const auto f = files.find(rel);
        if (f == files.end()) throw InputError(mpath.string() + ": '" + rel + "' of sample " + std::to_string(k) + " is not in the manifest");
        sf.files.push_back(f->second);
      }
      samples[k] = {i, std::move(sf)};
    }
  }
  for (int64_t k = 0; k < spec->total; ++k)
    if (!samples.count(k))
      throw InputError("sample " + std::to_string(k) + " of " + std::to_string(spec->total) +
                       " is in none of the inputs (valid: every shard i/n of the command)");

  const fs::path out = StagedDir::NormalizedOut(out_dir);
  std::error_code ec;
  // --out may be the folder of `preflight slurm dataset` (issue 20): it holds shards/ (the inputs)
  // and slurm/ (the scripts and logs), which the merge keeps, and maybe the dataset outputs of an
  // earlier merge of the same shards, which it replaces. Anything else is refused.
  static const std::set<std::string> kDatasetNames = {"images", "instance", "depth", "clouds", "cases", "samples",
                                                      "annotations", "manifest.json", "command.json"};
  static const std::set<std::string> kKeptNames = {"shards", "slurm"};
  bool slurm_layout = false, has_outputs = false;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) throw InputError("output path '" + out.string() + "' exists and is not a folder");
    std::string foreign;
    for (fs::directory_iterator it(out, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name.rfind('.', 0) == 0) continue;  // staging folders (sim/files.h)
      if (kKeptNames.count(name)) slurm_layout = true;
      else if (kDatasetNames.count(name)) has_outputs = true;
      else if (foreign.empty()) foreign = name;
    }
    if (!overwrite && !foreign.empty())
      throw InputError("output folder '" + out.string() + "' holds '" + foreign +
                       "', which is not a dataset output (valid: a new folder, or the `preflight slurm dataset` folder "
                       "holding only shards/, slurm/ and this dataset's outputs); use another --out, or --overwrite");
    if (!overwrite && has_outputs && !slurm_layout)
      throw InputError("output folder '" + out.string() + "' is not empty; use another --out, or --overwrite to replace it whole");
  }
  StagedDir dir(out);
  std::vector<SampleFiles> list;
  for (auto& [k, v] : samples) {
    for (const FileEntry& f : v.second.files) {
      const fs::path dst = dir.Path(f.path);
      fs::create_hard_link(fs::path(inputs[v.first]) / f.path, dst, ec);
      if (ec) {
        ec.clear();
        fs::copy_file(fs::path(inputs[v.first]) / f.path, dst, fs::copy_options::overwrite_existing, ec);
        if (ec) throw RuntimeFailure("cannot copy '" + f.path + "' into '" + dir.staging().string() + "': " + ec.message());
      }
    }
    list.push_back(std::move(v.second));
  }
  DatasetReport r = Assemble(dir, *spec, "0/1", std::move(list));
  ordered_json cmd;
  cmd["format"] = "preflight-command/1";
  cmd["command"] = "dataset merge";
  cmd["preflight_version"] = VersionString();
  cmd["inputs"] = {{"dataset", spec->Command()}, {"shards", inputs}};
  dir.Write("command.json", DumpJson(cmd, 2));
  if (slurm_layout) {
    // Keep shards/ and slurm/; replace this dataset's outputs (a re-run of the merge job).
    for (const std::string& name : kDatasetNames) {
      fs::remove_all(out / name, ec);
      if (ec) throw RuntimeFailure("cannot replace '" + (out / name).string() + "': " + ec.message());
    }
    dir.Commit();
  } else {
    dir.CommitReplacing();
  }
  r.summary = "merged " + std::to_string(inputs.size()) + " shards: " + std::to_string(r.images) + " images, " +
              std::to_string(r.annotations) + " annotations of " + std::to_string(r.samples) + " samples to " +
              out_dir + r.summary;
  return r;
}

}  // namespace preflight
