#pragma once

// The ray caster shared by both renderers. Everything is done in the sensor frame S, where the
// ray of pixel (u, v) is t * (a_u, b_v, 1) with a_u = (u - cx) / fx and b_v = (v - cy) / fy, so the
// ray parameter t of a hit is its z-depth. A convex piece is the set n . p <= c over its planes; a
// ray enters it at the largest entering-plane parameter and leaves at the smallest exiting one.
// Each piece is only tested over the pixel rectangle its corners project to (screen-space
// bounding-volume culling), so objects outside the view cost nothing.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "apo/common/workcell.hpp"
#include "apo/sensor_sim/scene.hpp"

namespace apo::sensor_sim::detail {

struct PixelRays {
  int width = 0;
  int height = 0;
  std::vector<float> a;  // per column
  std::vector<float> b;  // per row
  // 1 / |(a_u, b_v, 1)| per pixel, row-major: turns a z-depth into a distance along the ray.
  std::vector<float> inv_length;
};

PixelRays make_rays(const CameraIntrinsics& k);

// make_rays(k), computed once per sensor: the rays are the same for every image, so the last set
// is kept per thread.
const PixelRays& cached_rays(const CameraIntrinsics& k);

// n . p <= c in S.
struct Plane {
  float nx = 0.0F;
  float ny = 0.0F;
  float nz = 0.0F;
  float c = 0.0F;
};

// Inclusive pixel rectangle; empty if u0 > u1 or v0 > v1.
struct PixelRect {
  int u0 = 0;
  int u1 = -1;
  int v0 = 0;
  int v1 = -1;
  bool empty() const { return u0 > u1 || v0 > v1; }
};

// The smallest rectangle holding both (an empty one adds nothing).
PixelRect unite(const PixelRect& a, const PixelRect& b);

struct PieceRef {
  int first_plane = 0;
  int plane_count = 0;
  PixelRect rect;
};

// The planes of some scene objects in S, ready to cast. A surface id is a plane index; it names
// the object it belongs to and the plane's normals in S and W.
struct CastGeometry {
  std::vector<Plane> planes;
  std::vector<int> plane_object;                // object index (in the caller's numbering)
  std::vector<Eigen::Vector3d> plane_normal_W;  // outward unit normal in W
  std::vector<PieceRef> pieces;
  PixelRect bounds;  // union of the piece rectangles
};

// The rectangle of pixels whose rays may hit the convex hull of `points_S`; the whole image if a
// point is at or behind the sensor plane.
PixelRect project_rect(const std::vector<Eigen::Vector3d>& points_S, const CameraIntrinsics& k);

// Appends `object` (numbered `object_index`) to `geometry`, with X_SW the world in S.
void add_object(const SceneObject& object, int object_index, const Pose& X_SW,
                const CameraIntrinsics& k, CastGeometry& geometry);

// Casts every piece of `geometry` into the z-buffer (depth, surface id = plane index + surface
// offset): a pixel is overwritten where a piece is hit nearer than its current depth. Returns the
// number of pixel writes. If `mark` is not null, written pixels are set to 1 there.
std::int64_t cast(const PixelRays& rays, const CastGeometry& geometry, int surface_offset,
                  float* depth, std::int32_t* surface, std::uint8_t* mark = nullptr);

// A capsule in S: the points within `radius` of the segment a-b.
struct CapsuleS {
  Eigen::Vector3f a;
  Eigen::Vector3f b;
  float radius = 0.0F;
};

// The first hit of the ray t * d (t > 0) with the capsule: its parameter t and the outward normal
// at the hit, or false.
bool intersect_capsule(const CapsuleS& c, const Eigen::Vector3f& d, float& t, Eigen::Vector3f& n);

}  // namespace apo::sensor_sim::detail
