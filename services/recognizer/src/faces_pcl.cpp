// Face segmentation of a region with PCL's RANSAC plane fitting. The only file of the face
// fitter that includes PCL (its headers compile slowly).

#include <algorithm>
#include <cmath>
#include <deque>

#include <pcl/ModelCoefficients.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "face_model.hpp"

namespace apo::recognizer::detail {
namespace {

// Pixel-connected components of `members` (indices into region.pixels), 8-neighbourhood with
// gaps of up to one missing pixel bridged.
std::vector<std::vector<int>> components(const Region& region, const std::vector<int>& members,
                                         int image_width) {
  if (members.empty()) {
    return {};
  }
  int u0 = image_width;
  int v0 = 1 << 30;
  int u1 = -1;
  int v1 = -1;
  for (const int m : members) {
    const int i = region.pixels[static_cast<std::size_t>(m)];
    u0 = std::min(u0, i % image_width);
    u1 = std::max(u1, i % image_width);
    v0 = std::min(v0, i / image_width);
    v1 = std::max(v1, i / image_width);
  }
  const int bw = u1 - u0 + 1;
  const int bh = v1 - v0 + 1;
  std::vector<int> slot(static_cast<std::size_t>(bw) * bh, -1);
  for (const int m : members) {
    const int i = region.pixels[static_cast<std::size_t>(m)];
    slot[static_cast<std::size_t>((i / image_width - v0) * bw + (i % image_width - u0))] = m;
  }
  std::vector<std::vector<int>> out;
  std::deque<int> queue;
  for (std::size_t s0 = 0; s0 < slot.size(); ++s0) {
    if (slot[s0] < 0) {
      continue;
    }
    std::vector<int> comp;
    queue.push_back(static_cast<int>(s0));
    comp.push_back(slot[s0]);
    slot[s0] = -1;
    while (!queue.empty()) {
      const int s = queue.front();
      queue.pop_front();
      const int su = s % bw;
      const int sv = s / bw;
      for (int dv = -2; dv <= 2; ++dv) {
        for (int du = -2; du <= 2; ++du) {
          const int nu = su + du;
          const int nv = sv + dv;
          if (nu < 0 || nv < 0 || nu >= bw || nv >= bh) {
            continue;
          }
          const std::size_t n = static_cast<std::size_t>(nv * bw + nu);
          if (slot[n] >= 0) {
            comp.push_back(slot[n]);
            slot[n] = -1;
            queue.push_back(static_cast<int>(n));
          }
        }
      }
    }
    out.push_back(std::move(comp));
  }
  return out;
}

}  // namespace

std::vector<ObservedFace> segment_faces(const Region& region, const DepthImage& image,
                                        const DepthNoise& noise,
                                        const FaceSegmentationParams& params) {
  // RANSAC on small faces may draw degenerate samples, which PCL reports as errors on the console
  // (SampleConsensusModelPlane::isSampleGood): expected, handled (the sample is redrawn), and not
  // worth a line on stderr per capture. Real failures surface as an empty result.
  static const bool quiet = [] {
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    return true;
  }();
  (void)quiet;
  std::vector<ObservedFace> faces;
  const std::size_t n = region.points_W.size();
  if (n < static_cast<std::size_t>(params.min_face_points)) {
    return faces;
  }
  const Eigen::Vector3d p_WS = image.X_WS.translation();
  double mean_range = 0.0;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(n);
  for (const Eigen::Vector3d& p : region.points_W) {
    cloud->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                   static_cast<float>(p.z())));
    mean_range += (p - p_WS).norm();
  }
  mean_range /= static_cast<double>(n);
  const double threshold =
      params.plane_distance_sigmas * noise.sigma_m(mean_range, image.intrinsics.fx);

  // SACSegmentation seeds its generator with a fixed value: the same region gives the same faces.
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(threshold);
  seg.setMaxIterations(params.ransac_iterations);
  seg.setInputCloud(cloud);

  pcl::IndicesPtr remaining(new pcl::Indices(n));
  for (std::size_t i = 0; i < n; ++i) {
    (*remaining)[i] = static_cast<int>(i);
  }
  const double cos_max = std::cos(params.max_normal_angle_rad);
  for (int attempt = 0; attempt < 2 * params.max_faces; ++attempt) {
    if (remaining->size() < static_cast<std::size_t>(params.min_face_points) ||
        static_cast<int>(faces.size()) >= params.max_faces) {
      break;
    }
    seg.setIndices(remaining);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    seg.segment(inliers, coefficients);
    if (inliers.indices.size() < static_cast<std::size_t>(params.min_face_points) ||
        coefficients.values.size() != 4) {
      break;
    }
    Eigen::Vector3d plane_n(coefficients.values[0], coefficients.values[1], coefficients.values[2]);
    plane_n.normalize();
    // Members: inliers whose own normal agrees (points on a fold between faces lie near both).
    std::vector<int> members;
    std::vector<char> taken(n, 0);
    for (const int i : inliers.indices) {
      taken[static_cast<std::size_t>(i)] = 1;
      const Eigen::Vector3d& nrm = region.normals_W[static_cast<std::size_t>(i)];
      if (nrm.isZero() || std::abs(nrm.dot(plane_n)) >= cos_max) {
        members.push_back(i);
      }
    }
    pcl::IndicesPtr rest(new pcl::Indices);
    for (const int i : *remaining) {
      if (taken[static_cast<std::size_t>(i)] == 0) {
        rest->push_back(i);
      }
    }
    remaining = rest;
    for (std::vector<int>& comp : components(region, members, image.width())) {
      if (comp.size() < static_cast<std::size_t>(params.min_face_points)) {
        continue;
      }
      ObservedFace f;
      std::vector<Eigen::Vector3d> pts;
      pts.reserve(comp.size());
      for (const int m : comp) {
        pts.push_back(region.points_W[static_cast<std::size_t>(m)]);
      }
      fit_plane(pts, p_WS, f.normal_W, f.offset_m);
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      const CameraIntrinsics& k = image.intrinsics;
      const Eigen::Matrix3d R_SW = image.X_WS.linear().transpose();
      const Eigen::Vector3d normal_in_s = R_SW * f.normal_W;
      const Pose X_SW = image.X_WS.inverse();
      for (std::size_t j = 0; j < pts.size(); ++j) {
        c += pts[j];
        // A pixel's footprint on a plane: z^2 / (fx fy |n . d|) for the ray d = (x, y, 1).
        const int i = region.pixels[static_cast<std::size_t>(comp[j])];
        const Eigen::Vector3d d((i % k.width - k.cx) / k.fx, (i / k.width - k.cy) / k.fy, 1.0);
        const double z = (X_SW * pts[j]).z();
        f.area_m2 += z * z / (k.fx * k.fy * std::max(0.05, std::abs(normal_in_s.dot(d))));
      }
      f.centroid_W = c / static_cast<double>(pts.size());
      f.members = std::move(comp);
      faces.push_back(std::move(f));
    }
  }
  std::stable_sort(faces.begin(), faces.end(), [](const ObservedFace& a, const ObservedFace& b) {
    return a.area_m2 > b.area_m2;
  });
  return faces;
}

}  // namespace apo::recognizer::detail
