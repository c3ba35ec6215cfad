#include "apo/relation_classifier/polygon.hpp"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace apo::relation_classifier {
namespace {

using Eigen::Vector2d;

Polygon2 rectangle(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// The castle's crenellated front (Fig. 13a) in its x-z plane, counter-clockwise: 10 x 8 cm with
// two 2 x 2 cm crenels; area 72 cm^2.
Polygon2 castle_front() {
  return {{-5, -4}, {5, -4}, {5, 4},  {3, 4},  {3, 2},  {1, 2},
          {1, 4},   {-1, 4}, {-1, 2}, {-3, 2}, {-3, 4}, {-5, 4}};
}

Polygon2 reversed(Polygon2 p) { return {p.rbegin(), p.rend()}; }

double triangulated_area(const Polygon2& p) {
  double area = 0.0;
  for (const auto& t : triangulate(p)) {
    const Polygon2 tri = {p[static_cast<std::size_t>(t[0])], p[static_cast<std::size_t>(t[1])],
                          p[static_cast<std::size_t>(t[2])]};
    EXPECT_GT(signed_area(tri), 0.0);
    area += signed_area(tri);
  }
  return area;
}

TEST(relation_polygon, SignedAreaFollowsOrientation) {
  EXPECT_DOUBLE_EQ(signed_area(rectangle(0, 0, 2, 3)), 6.0);
  EXPECT_DOUBLE_EQ(signed_area(reversed(rectangle(0, 0, 2, 3))), -6.0);
}

TEST(relation_polygon, TriangulatesNonConvexPolygonsInEitherOrientation) {
  EXPECT_EQ(triangulate(castle_front()).size(), 10u);
  EXPECT_NEAR(triangulated_area(castle_front()), 72.0, 1e-12);
  EXPECT_NEAR(triangulated_area(reversed(castle_front())), 72.0, 1e-12);
  const Polygon2 l_shape = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  EXPECT_NEAR(triangulated_area(l_shape), 3.0, 1e-12);
}

TEST(relation_polygon, TriangulationSkipsCollinearVertices) {
  const Polygon2 square_with_midpoints = {{0, 0}, {1, 0}, {2, 0}, {2, 2}, {1, 2}, {0, 2}};
  EXPECT_NEAR(triangulated_area(square_with_midpoints), 4.0, 1e-12);
  EXPECT_TRUE(triangulate(Polygon2{{0, 0}, {1, 0}}).empty());
}

TEST(relation_polygon, ConvexOverlapOfRectangles) {
  EXPECT_NEAR(convex_overlap_area(rectangle(0, 0, 2, 2), rectangle(1, 1, 3, 3)), 1.0, 1e-12);
  EXPECT_NEAR(convex_overlap_area(rectangle(0, 0, 2, 2), rectangle(0.5, 0.5, 1, 1)), 0.25, 1e-12);
  EXPECT_EQ(convex_overlap_area(rectangle(0, 0, 1, 1), rectangle(2, 0, 3, 1)), 0.0);
}

TEST(relation_polygon, TouchingAlongAnEdgeOrAtAVertexHasNoArea) {
  EXPECT_NEAR(overlap_area(rectangle(0, 0, 1, 1), rectangle(1, 0, 2, 1)), 0.0, 1e-15);
  EXPECT_NEAR(overlap_area(rectangle(0, 0, 1, 1), rectangle(1, 1, 2, 2)), 0.0, 1e-15);
}

TEST(relation_polygon, OverlapOfNonConvexPolygonsIsExact) {
  // The crenellated front against a plate that covers it up to z = 3: 10 x 6 below the crenel
  // floors plus three merlons of 2 x 1.
  EXPECT_NEAR(overlap_area(castle_front(), rectangle(-6, -5, 6, 3)), 66.0, 1e-9);
  EXPECT_NEAR(overlap_area(castle_front(), reversed(castle_front())), 72.0, 1e-9);
  // A bar across both crenels: it meets only the merlons: 3 merlons x 2 wide x 1 high.
  EXPECT_NEAR(overlap_area(castle_front(), rectangle(-6, 2.5, 6, 3.5)), 6.0, 1e-9);
  // Two L shapes, each three of the four unit squares of [0, 2]^2, the second turned by 180 deg
  // (and listed clockwise): they share two unit squares.
  const Polygon2 l = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  const Polygon2 l_turned = {{2, 2}, {0, 2}, {0, 1}, {1, 1}, {1, 0}, {2, 0}};
  EXPECT_NEAR(overlap_area(l, l_turned), 2.0, 1e-12);
}

TEST(relation_polygon, OverlapMatchesSamplingOnRandomPolygons) {
  // Star-shaped random polygons (simple by construction), checked against a fine grid count.
  std::mt19937 rng(1994);
  std::uniform_real_distribution<double> radius(0.3, 1.0);
  const auto star = [&](const Vector2d& centre, int n) {
    Polygon2 p;
    for (int i = 0; i < n; ++i) {
      const double a = 2.0 * 3.14159265358979323846 * i / n;
      p.push_back(centre + radius(rng) * Vector2d(std::cos(a), std::sin(a)));
    }
    return p;
  };
  const auto inside = [](const Polygon2& p, const Vector2d& q) {
    bool in = false;
    for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
      if ((p[i].y() > q.y()) != (p[j].y() > q.y()) &&
          q.x() < (p[j].x() - p[i].x()) * (q.y() - p[i].y()) / (p[j].y() - p[i].y()) + p[i].x()) {
        in = !in;
      }
    }
    return in;
  };
  for (int trial = 0; trial < 5; ++trial) {
    const Polygon2 a = star({0, 0}, 9);
    const Polygon2 b = star({0.4, 0.2}, 7);
    constexpr int kGrid = 400;
    const double cell = 4.0 / kGrid;
    int count = 0;
    for (int i = 0; i < kGrid; ++i) {
      for (int j = 0; j < kGrid; ++j) {
        const Vector2d q(-2.0 + (i + 0.5) * cell, -2.0 + (j + 0.5) * cell);
        count += inside(a, q) && inside(b, q) ? 1 : 0;
      }
    }
    EXPECT_NEAR(overlap_area(a, b), count * cell * cell, 0.02);
  }
}

TEST(relation_polygon, ConvexHullDropsInnerAndCollinearPoints) {
  const Polygon2 hull = convex_hull_2d({{0, 0}, {1, 0}, {2, 0}, {2, 2}, {0, 2}, {1, 1}});
  EXPECT_EQ(hull.size(), 4u);
  EXPECT_NEAR(signed_area(hull), 4.0, 1e-12);
}

}  // namespace
}  // namespace apo::relation_classifier
