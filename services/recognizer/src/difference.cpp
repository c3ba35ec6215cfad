#include "apo/recognizer/difference.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

namespace apo::recognizer {
namespace {

bool same(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy;
}

void clean(cv::Mat& mask, const DifferenceParams& p) {
  if (p.opening_px > 0) {
    const cv::Mat k = cv::getStructuringElement(
        cv::MORPH_RECT, cv::Size(2 * p.opening_px + 1, 2 * p.opening_px + 1));
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, k);
  }
  if (p.closing_px > 0) {
    const cv::Mat k = cv::getStructuringElement(
        cv::MORPH_ELLIPSE, cv::Size(2 * p.closing_px + 1, 2 * p.closing_px + 1));
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, k);
  }
}

}  // namespace

void check_capture(const DepthImage& image, const char* what) {
  const CameraIntrinsics& k = image.intrinsics;
  const std::string name(what);
  if (k.width <= 0 || k.height <= 0) {
    throw InputError(name + " capture is empty (" + std::to_string(k.width) + " x " +
                     std::to_string(k.height) + " pixels)");
  }
  const std::size_t expected = static_cast<std::size_t>(k.width) * k.height;
  if (image.depth_m.size() != expected) {
    throw InputError(name + " capture has " + std::to_string(image.depth_m.size()) +
                     " depth values for " + std::to_string(k.width) + " x " +
                     std::to_string(k.height) + " pixels");
  }
  if (!(k.fx > 0.0 && k.fy > 0.0) || !std::isfinite(k.cx) || !std::isfinite(k.cy)) {
    throw InputError(name + " capture has unusable intrinsics (focal lengths must be positive)");
  }
  if (!(image.max_depth_m > image.min_depth_m) || !(image.min_depth_m >= 0.0F)) {
    throw InputError(name + " capture has an empty depth range");
  }
  if (!is_rigid(image.X_WS, 1e-6)) {
    throw InputError(name + " capture has a non-rigid sensor pose");
  }
  bool any = false;
  for (int i = 0; i < static_cast<int>(expected) && !any; ++i) {
    any = image.is_return(i);
  }
  if (!any) {
    throw InputError(name + " capture has no returns (every pixel NaN or out of range)");
  }
}

void check_same_sensor(const DepthImage& pre, const DepthImage& post) {
  if (!same(pre.intrinsics, post.intrinsics)) {
    throw InputError("pre and post captures differ in size or intrinsics (" +
                     std::to_string(pre.width()) + " x " + std::to_string(pre.height()) + " vs " +
                     std::to_string(post.width()) + " x " + std::to_string(post.height()) + ")");
  }
  const PoseError e = pose_error(pre.X_WS, post.X_WS);
  if (e.translation_m > 1e-4 || e.rotation_rad > 1e-4) {
    throw InputError("pre and post captures come from different sensor poses (" +
                     std::to_string(e.translation_m) + " m, " + std::to_string(e.rotation_rad) +
                     " rad apart)");
  }
}

ChangeMask change_mask(const DepthImage& pre, const DepthImage& post, const DepthNoise& noise,
                       const DifferenceParams& params) {
  const int w = post.width();
  const int h = post.height();
  const double fx = post.intrinsics.fx;
  cv::Mat appeared(h, w, CV_8U, cv::Scalar(0));
  cv::Mat vanished(h, w, CV_8U, cv::Scalar(0));
  // sigma(z) tabulated in 1 mm steps over the depth range (it changes by far less per step).
  constexpr double kStep = 0.001;
  const double z_max = std::max(pre.max_depth_m, post.max_depth_m);
  std::vector<double> sigma2(static_cast<std::size_t>(z_max / kStep) + 2);
  for (std::size_t b = 0; b < sigma2.size(); ++b) {
    sigma2[b] = std::pow(noise.sigma_m((static_cast<double>(b) + 0.5) * kStep, fx), 2);
  }
  const auto sigma2_at = [&](double z) {
    return sigma2[std::min(sigma2.size() - 1, static_cast<std::size_t>(std::max(0.0, z) / kStep))];
  };
  for (int v = 0; v < h; ++v) {
    auto* a_row = appeared.ptr<std::uint8_t>(v);
    auto* v_row = vanished.ptr<std::uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      const int i = v * w + u;
      if (!pre.is_return(i) || !post.is_return(i)) {
        continue;  // unknown; the closing fills such holes inside regions
      }
      const double z0 = pre.depth_m[static_cast<std::size_t>(i)];
      const double z1 = post.depth_m[static_cast<std::size_t>(i)];
      const double d = z1 - z0;
      if (std::abs(d) <= params.min_change_m) {
        continue;
      }
      const double tau2 = params.k_sigma * params.k_sigma * (sigma2_at(z0) + sigma2_at(z1));
      if (d * d > tau2) {
        (d < 0.0 ? a_row : v_row)[u] = 255;
      }
    }
  }
  clean(appeared, params);
  clean(vanished, params);
  ChangeMask mask;
  mask.width = w;
  mask.height = h;
  mask.label.assign(static_cast<std::size_t>(w) * h, ChangeMask::kNone);
  for (int v = 0; v < h; ++v) {
    const auto* a_row = appeared.ptr<std::uint8_t>(v);
    const auto* v_row = vanished.ptr<std::uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      // A pixel both (after the closing) counts as appeared: the new object is what the
      // recognizer must fit.
      if (a_row[u] != 0) {
        mask.label[static_cast<std::size_t>(v) * w + u] = ChangeMask::kAppeared;
      } else if (v_row[u] != 0) {
        mask.label[static_cast<std::size_t>(v) * w + u] = ChangeMask::kVanished;
      }
    }
  }
  return mask;
}

Region make_region(Region::Kind kind, const std::vector<int>& pixels, const DepthImage& image,
                   const DepthNoise& noise, int normal_radius_px) {
  Region r;
  r.kind = kind;
  r.area_px = static_cast<int>(pixels.size());
  const int w = image.width();
  for (const int i : pixels) {
    if (!image.is_return(i)) {
      continue;
    }
    const double z = image.depth_m[static_cast<std::size_t>(i)];
    r.pixels.push_back(i);
    r.points_W.push_back(image.X_WS * image.point_in_sensor(i % w, i / w, z));
  }
  estimate_normals(r, image, noise, normal_radius_px);
  return r;
}

void estimate_normals(Region& region, const DepthImage& image, const DepthNoise& noise,
                      int radius) {
  const int w = image.width();
  const int h = image.height();
  region.normals_W.assign(region.points_W.size(), Eigen::Vector3d::Zero());
  if (region.pixels.empty()) {
    return;
  }
  // Region membership by pixel, over the region's bounding box.
  int u0 = w, v0 = h, u1 = -1, v1 = -1;
  for (const int i : region.pixels) {
    u0 = std::min(u0, i % w);
    u1 = std::max(u1, i % w);
    v0 = std::min(v0, i / w);
    v1 = std::max(v1, i / w);
  }
  const int bw = u1 - u0 + 1;
  const int bh = v1 - v0 + 1;
  std::vector<int> slot(static_cast<std::size_t>(bw) * bh, -1);
  for (std::size_t k = 0; k < region.pixels.size(); ++k) {
    const int i = region.pixels[k];
    slot[static_cast<std::size_t>((i / w - v0) * bw + (i % w - u0))] = static_cast<int>(k);
  }
  const Eigen::Vector3d p_WS = image.X_WS.translation();
  for (std::size_t k = 0; k < region.pixels.size(); ++k) {
    const int i = region.pixels[k];
    const int u = i % w;
    const int v = i / w;
    const Eigen::Vector3d& c = region.points_W[k];
    const double footprint = (c - p_WS).norm() / image.intrinsics.fx;
    const double max_d2 = std::pow(3.0 * (radius + 1) * footprint, 2);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d sum2 = Eigen::Matrix3d::Zero();
    int n = 0;
    for (int dv = -radius; dv <= radius; ++dv) {
      const int vv = v + dv;
      if (vv < v0 || vv > v1) {
        continue;
      }
      for (int du = -radius; du <= radius; ++du) {
        const int uu = u + du;
        if (uu < u0 || uu > u1) {
          continue;
        }
        const int s = slot[static_cast<std::size_t>((vv - v0) * bw + (uu - u0))];
        if (s < 0) {
          continue;
        }
        const Eigen::Vector3d& p = region.points_W[static_cast<std::size_t>(s)];
        if ((p - c).squaredNorm() > max_d2) {
          continue;
        }
        sum += p;
        sum2 += p * p.transpose();
        ++n;
      }
    }
    if (n < 5) {
      continue;
    }
    const Eigen::Vector3d mean = sum / n;
    const Eigen::Vector3d ray = (c - p_WS).normalized();
    const double z = (c - p_WS).dot(image.X_WS.linear().col(2));
    const double sigma = noise.sigma_m(z, image.intrinsics.fx);
    const Eigen::Matrix3d cov =
        sum2 / n - mean * mean.transpose() - sigma * sigma * ray * ray.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d nrm = es.eigenvectors().col(0);
    if (nrm.dot(p_WS - c) < 0.0) {
      nrm = -nrm;
    }
    region.normals_W[k] = nrm.normalized();
  }
}

std::vector<Region> extract_regions(const ChangeMask& mask, const DepthImage& pre,
                                    const DepthImage& post, const DepthNoise& noise,
                                    const DifferenceParams& params) {
  std::vector<Region> regions;
  for (const std::uint8_t kind : {ChangeMask::kAppeared, ChangeMask::kVanished}) {
    cv::Mat m(mask.height, mask.width, CV_8U);
    for (int v = 0; v < mask.height; ++v) {
      auto* row = m.ptr<std::uint8_t>(v);
      for (int u = 0; u < mask.width; ++u) {
        row[u] = mask.label[static_cast<std::size_t>(v) * mask.width + u] == kind ? 255 : 0;
      }
    }
    cv::Mat labels;
    cv::Mat stats;
    cv::Mat centroids;
    const int n = cv::connectedComponentsWithStats(m, labels, stats, centroids, 8, CV_32S);
    std::vector<std::vector<int>> pixels(static_cast<std::size_t>(n));
    for (int v = 0; v < mask.height; ++v) {
      const auto* row = labels.ptr<int>(v);
      for (int u = 0; u < mask.width; ++u) {
        if (row[u] > 0 && stats.at<int>(row[u], cv::CC_STAT_AREA) >= params.min_region_px) {
          pixels[static_cast<std::size_t>(row[u])].push_back(v * mask.width + u);
        }
      }
    }
    const bool appeared = kind == ChangeMask::kAppeared;
    std::vector<Region> of_kind;
    for (int l = 1; l < n; ++l) {
      if (pixels[static_cast<std::size_t>(l)].empty()) {
        continue;
      }
      Region r = make_region(appeared ? Region::Kind::kAppeared : Region::Kind::kVanished,
                             pixels[static_cast<std::size_t>(l)], appeared ? post : pre, noise,
                             params.normal_radius_px);
      if (static_cast<int>(r.points_W.size()) >= 3) {
        of_kind.push_back(std::move(r));
      }
    }
    std::stable_sort(of_kind.begin(), of_kind.end(),
                     [](const Region& a, const Region& b) { return a.area_px > b.area_px; });
    for (Region& r : of_kind) {
      regions.push_back(std::move(r));
    }
  }
  return regions;
}

}  // namespace apo::recognizer
