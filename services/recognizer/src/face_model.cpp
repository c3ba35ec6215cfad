#include "face_model.hpp"

#include <numeric>

#include <Eigen/Eigenvalues>

namespace apo::recognizer::detail {
namespace {

int find_root(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    parent[static_cast<std::size_t>(i)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

bool coplanar(const Face& a, const Face& b) {
  return a.normal_O.dot(b.normal_O) > 1.0 - 1e-9 && std::abs(a.offset_m - b.offset_m) < 1e-9;
}

}  // namespace

FaceModel::FaceModel(const ObjectModel& m) : model(&m), shape(m) {
  const Polyhedron& p = m.shape;
  const std::vector<Edge> all_edges = p.edges();
  std::vector<int> parent(p.faces.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const Edge& e : all_edges) {
    if (e.faces[0] < 0 || e.faces[1] < 0) {
      continue;
    }
    const Face& f0 = p.faces[static_cast<std::size_t>(e.faces[0])];
    const Face& f1 = p.faces[static_cast<std::size_t>(e.faces[1])];
    if (coplanar(f0, f1)) {
      parent[static_cast<std::size_t>(find_root(parent, e.faces[0]))] =
          find_root(parent, e.faces[1]);
    } else {
      const Eigen::Vector3d& a = p.vertices_O[static_cast<std::size_t>(e.vertices[0])];
      const Eigen::Vector3d& b = p.vertices_O[static_cast<std::size_t>(e.vertices[1])];
      // faces[0] runs a -> b counter-clockwise seen from outside: its interior is on the left,
      // n x (b - a); faces[1] runs b -> a.
      edges.push_back({a, b, f0.normal_O, f0.offset_m, (b - a).cross(f0.normal_O).normalized()});
      edges.push_back({b, a, f1.normal_O, f1.offset_m, (a - b).cross(f1.normal_O).normalized()});
    }
  }
  std::vector<int> group_of(p.faces.size(), -1);
  for (std::size_t f = 0; f < p.faces.size(); ++f) {
    const int root = find_root(parent, static_cast<int>(f));
    if (group_of[static_cast<std::size_t>(root)] < 0) {
      group_of[static_cast<std::size_t>(root)] = static_cast<int>(groups.size());
      FaceGroup g;
      g.normal_O = p.faces[f].normal_O;
      g.offset_m = p.faces[f].offset_m;
      groups.push_back(g);
    }
    FaceGroup& g = groups[static_cast<std::size_t>(group_of[static_cast<std::size_t>(root)])];
    g.faces.push_back(static_cast<int>(f));
    std::vector<Eigen::Vector3d> poly;
    for (const int v : p.faces[f].loop) {
      poly.push_back(p.vertices_O[static_cast<std::size_t>(v)]);
    }
    // Area centroid by a fan of signed triangles (right for non-convex simple polygons).
    double area = 0.0;
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
      const double a = 0.5 * (poly[i] - poly[0]).cross(poly[i + 1] - poly[0]).dot(g.normal_O);
      area += a;
      moment += a * (poly[0] + poly[i] + poly[i + 1]) / 3.0;
    }
    g.centroid_O = (g.centroid_O * g.area_m2 + moment) / (g.area_m2 + area);
    g.area_m2 += area;
    g.polygons_O.push_back(std::move(poly));
  }
  const Eigen::AlignedBox3d b = p.bounds();
  diameter_m = (b.max() - b.min()).norm();
}

void fit_plane(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& toward,
               Eigen::Vector3d& normal, double& offset) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    mean += p;
  }
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    cov += (p - mean) * (p - mean).transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  normal = es.eigenvectors().col(0).normalized();
  if (normal.dot(toward - mean) < 0.0) {
    normal = -normal;
  }
  offset = normal.dot(mean);
}

}  // namespace apo::recognizer::detail
