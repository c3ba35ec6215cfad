#include "apo/relation_classifier/polygon.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>

namespace apo::relation_classifier {
namespace {

using Eigen::Vector2d;

// Cross product of (b - a) and (c - a): twice the signed area of the triangle a, b, c.
double cross(const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

// The squared size of the polygon's bounding box, to make area tolerances scale-free.
double squared_extent(std::span<const Vector2d> polygon) {
  Vector2d lo = polygon.front();
  Vector2d hi = polygon.front();
  for (const Vector2d& p : polygon) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).squaredNorm();
}

// True if p lies inside or on the counter-clockwise triangle a, b, c (within eps of twice the
// area).
bool in_triangle(const Vector2d& p, const Vector2d& a, const Vector2d& b, const Vector2d& c,
                 double eps) {
  return cross(a, b, p) >= -eps && cross(b, c, p) >= -eps && cross(c, a, p) >= -eps;
}

}  // namespace

double signed_area(std::span<const Vector2d> polygon) {
  double twice = 0.0;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vector2d& p = polygon[i];
    const Vector2d& q = polygon[(i + 1) % n];
    twice += p.x() * q.y() - p.y() * q.x();
  }
  return 0.5 * twice;
}

std::vector<std::array<int, 3>> triangulate(std::span<const Vector2d> polygon) {
  std::vector<std::array<int, 3>> triangles;
  const int n = static_cast<int>(polygon.size());
  if (n < 3) {
    return triangles;
  }
  triangles.reserve(static_cast<std::size_t>(n - 2));
  // Work on a counter-clockwise index list.
  std::vector<int> ring(static_cast<std::size_t>(n));
  std::iota(ring.begin(), ring.end(), 0);
  if (signed_area(polygon) < 0.0) {
    std::reverse(ring.begin(), ring.end());
  }
  const double eps = 1e-12 * squared_extent(polygon);
  const auto at = [&](int i) -> const Vector2d& { return polygon[static_cast<std::size_t>(i)]; };

  while (ring.size() > 3) {
    const std::size_t m = ring.size();
    bool clipped = false;
    std::size_t most_convex = 0;
    double most_convex_cross = -1.0;
    for (std::size_t k = 0; k < m && !clipped; ++k) {
      const int a = ring[(k + m - 1) % m];
      const int b = ring[k];
      const int c = ring[(k + 1) % m];
      const double turn = cross(at(a), at(b), at(c));
      if (std::abs(turn) <= eps) {
        // A collinear vertex: dropping it leaves the same region.
        ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(k));
        clipped = true;
        break;
      }
      if (turn < 0.0) {
        continue;  // reflex
      }
      if (turn > most_convex_cross) {
        most_convex_cross = turn;
        most_convex = k;
      }
      bool ear = true;
      for (const int p : ring) {
        if (p == a || p == b || p == c) {
          continue;
        }
        if (at(p) == at(a) || at(p) == at(b) || at(p) == at(c)) {
          continue;
        }
        if (in_triangle(at(p), at(a), at(b), at(c), eps)) {
          ear = false;
          break;
        }
      }
      if (ear) {
        triangles.push_back({a, b, c});
        ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(k));
        clipped = true;
      }
    }
    if (!clipped) {
      // Only reachable through rounding on a nearly degenerate polygon: clip the most convex
      // vertex so that the loop always ends.
      const std::size_t k = most_convex;
      triangles.push_back({ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]});
      ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(k));
    }
  }
  if (std::abs(cross(at(ring[0]), at(ring[1]), at(ring[2]))) > eps) {
    triangles.push_back({ring[0], ring[1], ring[2]});
  }
  return triangles;
}

void clip_convex(std::span<const Vector2d> subject, std::span<const Vector2d> clip, Polygon2& out) {
  out.assign(subject.begin(), subject.end());
  Polygon2 input;
  const std::size_t n = clip.size();
  for (std::size_t i = 0; i < n && !out.empty(); ++i) {
    const Vector2d& a = clip[i];
    const Vector2d& b = clip[(i + 1) % n];
    input.swap(out);
    out.clear();
    const std::size_t m = input.size();
    for (std::size_t j = 0; j < m; ++j) {
      const Vector2d& p = input[j];
      const Vector2d& q = input[(j + 1) % m];
      const double sp = cross(a, b, p);
      const double sq = cross(a, b, q);
      if (sp >= 0.0) {
        out.push_back(p);
      }
      if ((sp >= 0.0) != (sq >= 0.0)) {
        out.push_back(p + (q - p) * (sp / (sp - sq)));
      }
    }
  }
}

double convex_overlap_area(std::span<const Vector2d> a, std::span<const Vector2d> b) {
  Polygon2 piece;
  clip_convex(a, b, piece);
  return piece.size() < 3 ? 0.0 : std::max(0.0, signed_area(piece));
}

double overlap_area(std::span<const Vector2d> a, std::span<const Vector2d> b) {
  const auto ta = triangulate(a);
  const auto tb = triangulate(b);
  double area = 0.0;
  std::array<Vector2d, 3> p;
  std::array<Vector2d, 3> q;
  for (const auto& i : ta) {
    for (int k = 0; k < 3; ++k) {
      p[static_cast<std::size_t>(k)] = a[static_cast<std::size_t>(i[static_cast<std::size_t>(k)])];
    }
    for (const auto& j : tb) {
      for (int k = 0; k < 3; ++k) {
        q[static_cast<std::size_t>(k)] =
            b[static_cast<std::size_t>(j[static_cast<std::size_t>(k)])];
      }
      area += convex_overlap_area(p, q);
    }
  }
  return area;
}

Polygon2 convex_hull_2d(std::vector<Vector2d> points) {
  std::sort(points.begin(), points.end(), [](const Vector2d& a, const Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) {
    return points;
  }
  Polygon2 hull(2 * points.size());
  std::size_t k = 0;
  for (const Vector2d& p : points) {  // lower chain
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0.0) {
      --k;
    }
    hull[k++] = p;
  }
  const std::size_t lower = k + 1;
  for (auto it = points.rbegin() + 1; it != points.rend(); ++it) {  // upper chain
    while (k >= lower && cross(hull[k - 2], hull[k - 1], *it) <= 0.0) {
      --k;
    }
    hull[k++] = *it;
  }
  hull.resize(k - 1);  // the last point repeats the first
  return hull;
}

}  // namespace apo::relation_classifier
