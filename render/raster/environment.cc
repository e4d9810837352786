#include "render/raster/environment.h"

#include <cmath>
#include <list>
#include <string>

#include "assets/mesh_builder.h"
#include "sim/error.h"
#include "sim/frames.h"
#include "sim/rng.h"

namespace preflight {
namespace {

// Robot lane around the aircraft kept free of movable clutter, so the walk-around checkpoints
// (a few metres from the skin) are not blocked by a randomly parked truck.
constexpr double kRobotLaneM = 8.0;
constexpr double kGroundSinkM = 0.001;

// Collects the pieces of one object in a std::list (stable references while several pieces are
// being filled) and moves them into the model on the next Begin() / Flush().
struct Builder {
  Model* model = nullptr;
  int object = 0;
  std::string prefix;
  std::list<Part> staged;

  void Begin(const std::string& kind) {
    Flush();
    prefix = "env/" + kind + "_" + std::to_string(object++) + "/";
  }
  TriangleMesh& Piece(const std::string& piece, const std::string& material) {
    staged.emplace_back();
    staged.back().name = prefix + piece;
    staged.back().material = material;
    return staged.back().mesh;
  }
  void Flush() {
    for (Part& p : staged)
      if (!p.mesh.Empty()) model->AddPart(p.name, p.material).mesh = std::move(p.mesh);
    staged.clear();
  }
};

Eigen::Isometry3d Pose2(double x, double y, double heading, double z = 0) { return PlanarPose(x, y, heading, z); }
Eigen::Isometry3d Local(const Eigen::Isometry3d& X, double x, double y, double z) {
  return X * Eigen::Translation3d(x, y, z);
}

void AddWheels(TriangleMesh* m, const Eigen::Isometry3d& X, double length, double width, double r) {
  // Cylinders along local Y (AddCylinder extrudes along local +X: rotate +X onto +Y).
  const Eigen::Matrix3d R = RotZ(M_PI / 2);
  for (double sx : {-0.35 * length, 0.35 * length})
    for (double sy : {-0.5 * width - 0.12, 0.5 * width - 0.10}) {
      Eigen::Isometry3d W = Local(X, sx, sy, r);
      W.linear() = W.linear() * R;
      AddCylinder(m, r, 0.22, 16, W, true);
    }
}

void AddTruck(Builder* b, Rng* rng, const Eigen::Isometry3d& X) {
  static const char* kColors[] = {"chock_yellow", "paint_white", "clutter_grey", "paint_livery_blue"};
  const std::string color = kColors[rng->UniformInt(0, 3)];
  const int kind = static_cast<int>(rng->UniformInt(0, 2));
  b->Begin(kind == 0 ? "truck" : kind == 1 ? "tug" : "loader");
  TriangleMesh& body = b->Piece("body", color);
  TriangleMesh& glass = b->Piece("windows", "glass_dark");
  TriangleMesh& wheels = b->Piece("wheels", "rubber_black");
  if (kind == 0) {  // catering/fuel truck: cab + box body
    AddBox(&body, {1.0, 1.2, 1.1}, Local(X, 2.6, 0, 1.55));
    AddBox(&body, {2.6, 1.25, 1.5}, Local(X, -0.9, 0, 2.0));
    AddBox(&glass, {0.05, 1.0, 0.4}, Local(X, 3.62, 0, 2.0));
    AddWheels(&wheels, Local(X, 0, 0, 0), 6.4, 2.4, 0.5);
  } else if (kind == 1) {  // low tow tractor
    AddBox(&body, {2.0, 1.1, 0.45}, Local(X, 0, 0, 0.85));
    AddBox(&body, {0.6, 1.0, 0.7}, Local(X, -1.2, 0, 1.95));
    AddBox(&glass, {0.03, 0.9, 0.35}, Local(X, -0.58, 0, 2.05));
    AddWheels(&wheels, X, 3.6, 2.0, 0.4);
  } else {  // belt loader: chassis + inclined belt
    AddBox(&body, {2.5, 0.9, 0.4}, Local(X, 0, 0, 0.9));
    Eigen::Isometry3d belt = Local(X, 0.5, 0, 2.0);
    belt.linear() = belt.linear() * RotY(-0.35);
    AddBox(&body, {3.5, 0.5, 0.08}, belt);
    AddBox(&glass, {0.4, 0.5, 0.5}, Local(X, -1.8, 0.2, 1.8));
    AddWheels(&wheels, X, 4.2, 1.8, 0.35);
  }
}

void AddPerson(Builder* b, Rng* rng, const Eigen::Isometry3d& X) {
  b->Begin("staff");
  const double h = rng->Uniform(1.62, 1.90);
  const double s = h / 1.75;
  // Profiles along local +X = up (rotate +X onto +Z).
  Eigen::Isometry3d up = X;
  up.linear() = up.linear() * RotY(-M_PI / 2);
  TriangleMesh& legs = b->Piece("legs", "clutter_grey");
  AddRevolution(&legs, {{0.0, 0.0}, {0.0, 0.16 * s}, {0.85 * s, 0.19 * s}, {0.85 * s, 0.0}}, 14, up);
  TriangleMesh& vest = b->Piece("vest", rng->Uniform() < 0.7 ? "chock_yellow" : "cover_red");
  AddRevolution(&vest, {{0.85 * s, 0.0}, {0.85 * s, 0.20 * s}, {1.25 * s, 0.23 * s}, {1.45 * s, 0.20 * s},
                        {1.47 * s, 0.0}},
                14, up);
  TriangleMesh& head = b->Piece("head", "chock_wood");
  std::vector<Eigen::Vector2d> sphere;
  for (int i = 0; i <= 10; ++i) {
    const double a = M_PI * i / 10;
    sphere.emplace_back(1.60 * s - 0.11 * s * std::cos(a), 0.11 * s * std::sin(a));
  }
  AddRevolution(&head, sphere, 14, up);
}

void AddCone(Builder* b, const Eigen::Isometry3d& X) {
  b->Begin("cone");
  Eigen::Isometry3d up = X;
  up.linear() = up.linear() * RotY(-M_PI / 2);
  TriangleMesh& base = b->Piece("base", "rubber_black");
  AddBox(&base, {0.2, 0.2, 0.02}, Local(X, 0, 0, 0.02));
  TriangleMesh& cone = b->Piece("body", "cover_red");
  AddRevolution(&cone, {{0.04, 0.17}, {0.75, 0.025}, {0.75, 0.0}}, 16, up);
  TriangleMesh& band = b->Piece("band", "paint_white");
  AddRevolution(&band, {{0.40, 0.105}, {0.52, 0.085}}, 16, up, 90);
}

void AddBuilding(Builder* b, Rng* rng, const Eigen::Isometry3d& X) {
  b->Begin("building");
  const double w = rng->Uniform(20, 60), d = rng->Uniform(12, 30), h = rng->Uniform(7, 22);
  TriangleMesh& wall = b->Piece("walls", rng->Uniform() < 0.5 ? "clutter_grey" : "hangar_concrete");
  AddBox(&wall, {0.5 * d, 0.5 * w, 0.5 * h}, Local(X, 0, 0, 0.5 * h));
  TriangleMesh& glass = b->Piece("windows", "glass_dark");
  // Window bands on the face towards the aircraft (local -X).
  for (double z = 3.0; z < h - 1.5; z += 3.5) AddBox(&glass, {0.05, 0.45 * w, 0.7}, Local(X, -0.5 * d - 0.05, 0, z));
  TriangleMesh& roof = b->Piece("roof", "metal_dark");
  AddBox(&roof, {0.5 * d + 0.3, 0.5 * w + 0.3, 0.3}, Local(X, 0, 0, h + 0.3));
}

bool InZone(const Eigen::AlignedBox3d& box, double grow, double x, double y) {
  return x > box.min().x() - grow && x < box.max().x() + grow && y > box.min().y() - grow && y < box.max().y() + grow;
}

// Uniform point in the box grown by `outer` but outside the box grown by `inner`.
bool SampleRing(Rng* rng, const Eigen::AlignedBox3d& box, double inner, double outer, double* x, double* y) {
  for (int tries = 0; tries < 64; ++tries) {
    *x = rng->Uniform(box.min().x() - outer, box.max().x() + outer);
    *y = rng->Uniform(box.min().y() - outer, box.max().y() + outer);
    if (!InZone(box, inner, *x, *y)) return true;
  }
  return false;
}

int Count(double base, double density) { return static_cast<int>(std::lround(base * density)); }

void BuildTarmac(Builder* b, Rng* rng, const Eigen::AlignedBox3d& box, double density) {
  const Eigen::Vector3d c = box.center();
  const int buildings = density > 0 ? 3 + Count(3, density) : 0;
  for (int i = 0; i < buildings; ++i) {
    const double az = rng->Uniform(-M_PI, M_PI), r = rng->Uniform(70, 160);
    const double x = c.x() + r * std::cos(az), y = c.y() + r * std::sin(az);
    AddBuilding(b, rng, Pose2(x, y, az));  // local -X faces the aircraft
  }
  double x, y;
  // Vehicles reach ~3.7 m from their reference point, people 0.25 m: keep whole footprints
  // out of the robot lane.
  for (int i = 0; i < Count(6, density); ++i)
    if (SampleRing(rng, box, kRobotLaneM + 4.0, 45, &x, &y)) AddTruck(b, rng, Pose2(x, y, rng->Uniform(-M_PI, M_PI)));
  for (int i = 0; i < Count(6, density); ++i)
    if (SampleRing(rng, box, kRobotLaneM + 0.5, 30, &x, &y)) AddPerson(b, rng, Pose2(x, y, rng->Uniform(-M_PI, M_PI)));
  for (int i = 0; i < Count(8, density); ++i)
    if (SampleRing(rng, box, 3.0, kRobotLaneM, &x, &y)) AddCone(b, Pose2(x, y, 0));
}

void BuildHangar(Builder* b, Rng* rng, const Eigen::AlignedBox3d& box, double density) {
  const double g = 15.0;
  const double x0 = box.min().x() - g, x1 = box.max().x() + g, y0 = box.min().y() - g, y1 = box.max().y() + g;
  const double h = std::max(box.max().z() + 8.0, 20.0);
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1), hx = 0.5 * (x1 - x0), hy = 0.5 * (y1 - y0);
  b->Begin("hangar");
  TriangleMesh& wall = b->Piece("walls", "clutter_grey");
  AddBox(&wall, {0.2, hy, 0.5 * h}, Pose2(x0, cy, 0, 0.5 * h));
  AddBox(&wall, {0.2, hy, 0.5 * h}, Pose2(x1, cy, 0, 0.5 * h));
  AddBox(&wall, {hx, 0.2, 0.5 * h}, Pose2(cx, y0, 0, 0.5 * h));
  AddBox(&wall, {hx, 0.2, 0.5 * h}, Pose2(cx, y1, 0, 0.5 * h));
  TriangleMesh& skirting = b->Piece("skirting", "metal_dark");
  AddBox(&skirting, {0.25, hy, 0.6}, Pose2(x0, cy, 0, 0.6));
  AddBox(&skirting, {0.25, hy, 0.6}, Pose2(x1, cy, 0, 0.6));
  AddBox(&skirting, {hx, 0.25, 0.6}, Pose2(cx, y0, 0, 0.6));
  AddBox(&skirting, {hx, 0.25, 0.6}, Pose2(cx, y1, 0, 0.6));
  TriangleMesh& roof = b->Piece("roof", "paint_grey_belly");
  AddBox(&roof, {hx, hy, 0.2}, Pose2(cx, cy, 0, h + 0.2));
  TriangleMesh& truss = b->Piece("trusses", "metal_dark");
  for (double x = x0 + 6; x < x1; x += 8) AddBox(&truss, {0.15, hy, 0.6}, Pose2(x, cy, 0, h - 0.6));
  TriangleMesh& lamps = b->Piece("lights", kEmissiveMaterial);
  RasterEnvironment hangar;
  hangar.site = RasterSite::kHangar;
  for (const SpotLight& s : SiteLights(hangar, box))
    AddBox(&lamps, {1.2, 0.3, 0.05}, Pose2(s.p_A.x(), s.p_A.y(), 0, s.p_A.z() + 0.1));
  // Equipment along the walls and in the free floor outside the robot lane.
  const int n = Count(10, density);
  double x, y;
  for (int i = 0; i < n; ++i) {
    if (!SampleRing(rng, box, kRobotLaneM + 4.0, g - 1.5, &x, &y)) continue;
    const double heading = rng->Uniform() < 0.5 ? 0 : M_PI / 2;
    const int kind = static_cast<int>(rng->UniformInt(0, 2));
    if (kind == 0) {  // work platform on legs
      b->Begin("platform");
      TriangleMesh& frame = b->Piece("frame", "chock_yellow");
      const double ph = rng->Uniform(1.5, 4.0);
      AddBox(&frame, {1.5, 1.0, 0.06}, Pose2(x, y, heading, ph));
      for (double sx : {-1.4, 1.4})
        for (double sy : {-0.9, 0.9}) AddBox(&frame, {0.05, 0.05, 0.5 * ph}, Local(Pose2(x, y, heading), sx, sy, 0.5 * ph));
      AddBox(&frame, {1.5, 0.03, 0.5}, Local(Pose2(x, y, heading), 0, 1.0, ph + 0.5));
    } else if (kind == 1) {  // tool cabinet (red: a false-detection candidate for covers)
      b->Begin("cabinet");
      TriangleMesh& cab = b->Piece("body", rng->Uniform() < 0.5 ? "cover_red" : "clutter_grey");
      AddBox(&cab, {0.4, 0.6, 0.55}, Pose2(x, y, heading, 0.55 + 0.1));
      TriangleMesh& w = b->Piece("casters", "rubber_black");
      AddBox(&w, {0.35, 0.55, 0.05}, Pose2(x, y, heading, 0.05));
    } else {  // ground power unit / cart
      AddTruck(b, rng, Pose2(x, y, heading));
    }
  }
}

}  // namespace

Model BuildEnvironmentClutter(const RasterEnvironment& environment, const Eigen::AlignedBox3d& aircraft_bounds_A) {
  if (!std::isfinite(environment.clutter_density) || environment.clutter_density < 0)
    throw InputError("environment clutter_density = " + std::to_string(environment.clutter_density) +
                     ": expected a finite value >= 0");
  Model model;
  Eigen::AlignedBox3d box = aircraft_bounds_A;
  if (box.isEmpty()) box = Eigen::AlignedBox3d(Eigen::Vector3d(-5, -5, 0), Eigen::Vector3d(5, 5, 3));
  Rng rng(DeriveSeed(environment.seed, "raster_clutter"));
  Builder b;
  b.model = &model;
  if (environment.site == RasterSite::kTarmac)
    BuildTarmac(&b, &rng, box, environment.clutter_density);
  else
    BuildHangar(&b, &rng, box, environment.clutter_density);
  b.Flush();
  // Faces standing on the ground (box bottoms, wheel and cone footprints) are sunk by
  // kGroundSinkM: a face in the ground plane would fight the ground's depth (a speckle of
  // dark box bottom in the tarmac); below it, the ground hides it and no gap opens.
  for (Part& p : model.parts)
    for (Eigen::Vector3f& v : p.mesh.positions)
      if (std::abs(v.z()) < 1e-4f) v.z() = -static_cast<float>(kGroundSinkM);
  return model;
}

std::vector<SpotLight> SiteLights(const RasterEnvironment& environment, const Eigen::AlignedBox3d& aircraft_bounds_A) {
  std::vector<SpotLight> lights;
  Eigen::AlignedBox3d box = aircraft_bounds_A;
  if (box.isEmpty()) box = Eigen::AlignedBox3d(Eigen::Vector3d(-5, -5, 0), Eigen::Vector3d(5, 5, 3));
  const Eigen::Vector3d c = box.center();
  if (environment.site == RasterSite::kHangar) {
    const double h = std::max(box.max().z() + 8.0, 20.0) - 0.6;
    const double sx = box.sizes().x() + 20, sy = box.sizes().y() + 20;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 3; ++j) {
        SpotLight s;
        s.p_A = Eigen::Vector3d(c.x() + sx * ((i + 0.5) / 4 - 0.5), c.y() + sy * ((j + 0.5) / 3 - 0.5), h);
        s.direction_A = -Eigen::Vector3d::UnitZ();
        s.cone_half_angle_rad = 1.1;
        s.softness_rad = 0.6;
        s.intensity = 60;
        s.color = Eigen::Vector3d(1.0, 0.97, 0.92);
        lights.push_back(s);
      }
  } else if (environment.time != RasterTime::kDay) {
    // Apron flood-light masts at the stand corners, aimed at the aircraft.
    const double g = 35;
    for (int i = 0; i < 4; ++i) {
      SpotLight s;
      const double x = (i & 1) ? box.max().x() + g : box.min().x() - g;
      const double y = (i & 2) ? box.max().y() + g : box.min().y() - g;
      s.p_A = Eigen::Vector3d(x, y, 25);
      s.direction_A = (Eigen::Vector3d(c.x(), c.y(), 0) - s.p_A).normalized();
      s.cone_half_angle_rad = 0.6;
      s.softness_rad = 0.3;
      // Irradiance at the stand centre fixed (an apron is lit to a standard, whatever its size).
      const double d2 = (Eigen::Vector3d(c.x(), c.y(), 0) - s.p_A).squaredNorm();
      s.intensity = (environment.time == RasterTime::kNight ? 0.02 : 0.012) * d2;
      s.color = Eigen::Vector3d(1.0, 0.85, 0.62);  // sodium-ish
      lights.push_back(s);
    }
  }
  return lights;
}

}  // namespace preflight
