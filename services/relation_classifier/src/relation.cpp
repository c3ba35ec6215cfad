#include "apo/relation_classifier/relation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <memory_resource>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace apo::relation_classifier {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxAngleTolerance = 15.0 * kPi / 180.0;
// Below this length a normal has no direction.
constexpr double kMinNormalLength = 1e-12;
// Stack scratch for the working sets. 8 normals need well under 1 KiB; beyond a few dozen
// distinct directions the pmr vectors spill to the heap through the upstream resource.
constexpr std::size_t kScratchBytes = 8192;
// A contact direction "lies near" an axis when their cosine exceeds this (used to sign axes).
constexpr double kNearAxisCosine = 0.5;

// A group of nearly parallel unit directions: their sum and its normalized mean.
struct Group {
  Vector3d sum;
  Vector3d mean;
};

using Groups = std::pmr::vector<Group>;

// Adds unit direction d to the closest group within the merge angle, or starts a new group.
void add_to_groups(Groups& groups, const Vector3d& d, double merge_cosine) {
  Group* best = nullptr;
  double best_cosine = merge_cosine;
  for (Group& group : groups) {
    const double cosine = group.mean.dot(d);
    if (cosine >= best_cosine) {
      best_cosine = cosine;
      best = &group;
    }
  }
  if (best == nullptr) {
    groups.push_back({d, d});
    return;
  }
  best->sum += d;
  best->mean = best->sum.normalized();
}

// The dimension of the linear span of a set of unit vectors, decided with the angular tolerance:
// rank 1 when every vector is within the tolerance of one line, 2 when within the tolerance of
// one plane. Least squares (the eigenvectors of the scatter matrix) gives the line and the plane;
// the tolerance is then checked on every vector, not on the residual sum.
struct SpanFit {
  int rank = 0;
  Vector3d line = Vector3d::UnitZ();
  Vector3d plane_normal = Vector3d::UnitZ();
};

SpanFit fit_span(const Groups& groups, double sin_tolerance) {
  SpanFit fit;
  if (groups.empty()) {
    return fit;
  }
  Matrix3d scatter = Matrix3d::Zero();
  for (const Group& group : groups) {
    scatter.noalias() += group.mean * group.mean.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> solver;
  solver.computeDirect(scatter);
  fit.line = solver.eigenvectors().col(2).normalized();
  fit.plane_normal = solver.eigenvectors().col(0).normalized();
  bool on_line = true;
  bool on_plane = true;
  for (const Group& group : groups) {
    on_line = on_line && group.mean.cross(fit.line).norm() <= sin_tolerance;
    on_plane = on_plane && std::abs(group.mean.dot(fit.plane_normal)) <= sin_tolerance;
  }
  fit.rank = on_line ? 1 : (on_plane ? 2 : 3);
  return fit;
}

// N . d >= 0 for every contact, within the tolerance.
bool admissible(const Groups& contacts, const Vector3d& d, double sin_tolerance) {
  return std::all_of(contacts.begin(), contacts.end(),
                     [&](const Group& c) { return c.mean.dot(d) >= -sin_tolerance; });
}

// The axis flipped to agree with the first contact direction that lies near it.
Vector3d signed_toward_contacts(const Vector3d& axis, const Groups& contacts) {
  for (const Group& c : contacts) {
    const double cosine = c.mean.dot(axis);
    if (std::abs(cosine) > kNearAxisCosine) {
      return cosine < 0.0 ? Vector3d(-axis) : axis;
    }
  }
  return axis;
}

// An orthonormal basis (u, v) of the plane with unit normal n. u is the first contact direction
// with a clear component in the plane, projected, so that E and H report wall normals.
std::array<Vector3d, 2> plane_basis(const Vector3d& n, const Groups& contacts) {
  Vector3d u = n.unitOrthogonal();
  for (const Group& c : contacts) {
    const Vector3d in_plane = c.mean - c.mean.dot(n) * n;
    if (in_plane.norm() > kNearAxisCosine) {
      u = in_plane.normalized();
      break;
    }
  }
  return {u, n.cross(u).normalized()};
}

// The two rays of the set farthest apart: the boundary rays of a 2-D sector.
std::array<Vector3d, 2> widest_pair(const Groups& rays) {
  std::array<Vector3d, 2> pair = {rays.front().mean, rays.back().mean};
  double lowest_cosine = 2.0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    for (std::size_t j = i + 1; j < rays.size(); ++j) {
      const double cosine = rays[i].mean.dot(rays[j].mean);
      if (cosine < lowest_cosine) {
        lowest_cosine = cosine;
        pair = {rays[i].mean, rays[j].mean};
      }
    }
  }
  return pair;
}

// The one direction of a (nearly) single-ray set.
Vector3d mean_ray(const Groups& rays) {
  Vector3d sum = Vector3d::Zero();
  for (const Group& ray : rays) {
    sum += ray.mean;
  }
  return sum.norm() > kNearAxisCosine ? Vector3d(sum.normalized()) : rays.front().mean;
}

// Fig. 8 as a function of the two dimensions that define it: dim L (the lineality space, the
// maintaining motions) and dim span(C) (the admissible cone). 0 <= dim L <= dim span(C) <= 3 has
// exactly ten solutions, one per relation.
Relation relation_from_dimensions(int lineality_dim, int cone_dim) {
  switch (lineality_dim) {
    case 3:
      return Relation::kS;
    case 2:
      return cone_dim == 3 ? Relation::kA : Relation::kB;
    case 1:
      return cone_dim == 3 ? Relation::kC : (cone_dim == 2 ? Relation::kD : Relation::kE);
    default:
      break;
  }
  switch (cone_dim) {
    case 3:
      return Relation::kF;
    case 2:
      return Relation::kG;
    case 1:
      return Relation::kH;
    default:
      return Relation::kI;
  }
}

const std::array<Vector3d, 3>& standard_basis() {
  static const std::array<Vector3d, 3> basis = {Vector3d::UnitX(), Vector3d::UnitY(),
                                                Vector3d::UnitZ()};
  return basis;
}

// The structure of the admissible cone C = {d : N_i . d >= 0} = L (+) P: the dimension of its
// lineality space L and of its pointed part P = C n L^perp, with the geometry needed to report it.
struct ConeShape {
  int lineality_dim = 3;
  int pointed_dim = 0;
  Vector3d axis = Vector3d::UnitZ();  // rank(N) 1: the common normal axis; 2: the line L
  SpanFit ray_span;                   // of the extreme rays of P
};

// L = span(N)^perp, so dim L = 3 - rank(N). The extreme rays of the pointed P lie on two
// constraint planes each (within L^perp), so they are found among the intersections of those
// planes, kept when every constraint admits them. dim P is the rank of those rays. Fills `rays`.
ConeShape analyse_cone(const Groups& contacts, double merge_cosine, double sin_tolerance,
                       Groups& rays) {
  ConeShape shape;
  const SpanFit normal_span = fit_span(contacts, sin_tolerance);
  shape.lineality_dim = 3 - normal_span.rank;
  // Keeps +t and -t when every constraint admits them, merging rays closer than the tolerance.
  const auto add_admissible_rays = [&](const Vector3d& t) {
    for (const double sign : {1.0, -1.0}) {
      const Vector3d candidate = sign * t;
      if (admissible(contacts, candidate, sin_tolerance)) {
        add_to_groups(rays, candidate, merge_cosine);
      }
    }
  };
  switch (normal_span.rank) {
    case 1: {
      // All normals along +-a: L is the plane a^perp; P is the ray +a unless -a is a normal too.
      shape.axis = signed_toward_contacts(normal_span.line, contacts);
      const bool opposed = std::any_of(contacts.begin(), contacts.end(), [&](const Group& c) {
        return c.mean.dot(shape.axis) < 0.0;
      });
      if (!opposed) {
        rays.push_back({shape.axis, shape.axis});
        shape.pointed_dim = 1;
      }
      break;
    }
    case 2:
      // Coplanar normals: L is the line e = span(N)^perp; P lies in the plane of the normals,
      // where the constraint line of N_i is along e x N_i.
      shape.axis = normal_span.plane_normal;
      for (const Group& c : contacts) {
        add_admissible_rays(shape.axis.cross(c.mean).normalized());
      }
      shape.ray_span = fit_span(rays, sin_tolerance);
      shape.pointed_dim = std::min(shape.ray_span.rank, 2);
      break;
    case 3:
      // L = {0}: C is pointed; its candidate edges are N_i x N_j for non-parallel pairs.
      for (std::size_t i = 0; i < contacts.size(); ++i) {
        for (std::size_t j = i + 1; j < contacts.size(); ++j) {
          const Vector3d edge = contacts[i].mean.cross(contacts[j].mean);
          const double length = edge.norm();
          if (length > sin_tolerance) {  // parallel or opposite planes meet in no single line
            add_admissible_rays(edge / length);
          }
        }
      }
      shape.ray_span = fit_span(rays, sin_tolerance);
      shape.pointed_dim = shape.ray_span.rank;
      break;
    default:
      break;  // no contact: L = R^3
  }
  return shape;
}

// The lists documented on AdmissibleRegion, read off the cone's structure.
AdmissibleRegion make_region(Relation relation, const ConeShape& shape, const Groups& rays,
                             const Groups& contacts) {
  AdmissibleRegion region;
  const Vector3d& axis = shape.axis;
  switch (relation) {
    case Relation::kS:
      region.maintaining.assign(standard_basis().begin(), standard_basis().end());
      break;
    case Relation::kA:
    case Relation::kB: {
      const auto [u, v] = plane_basis(axis, contacts);
      region.maintaining = {u, v};
      if (relation == Relation::kA) {
        region.pure_detaching = {axis};
      } else {
        region.constraint = {axis, -axis};
      }
      break;
    }
    case Relation::kC: {
      region.maintaining = {axis, -axis};
      const auto [r1, r2] = widest_pair(rays);
      region.pure_detaching = {r1, r2};
      break;
    }
    case Relation::kD: {
      region.maintaining = {axis, -axis};
      const Vector3d ray = mean_ray(rays);
      region.pure_detaching = {ray};
      const Vector3d m = signed_toward_contacts(axis.cross(ray).normalized(), contacts);
      region.constraint = {m, -m};
      break;
    }
    case Relation::kE: {
      region.maintaining = {axis, -axis};
      const auto [u, v] = plane_basis(axis, contacts);
      region.constraint = {u, v};
      break;
    }
    case Relation::kF:
      for (const Group& ray : rays) {
        region.pure_detaching.push_back(ray.mean);
      }
      break;
    case Relation::kG: {
      const auto [r1, r2] = widest_pair(rays);
      region.pure_detaching = {r1, r2};
      // The normal of the arc's great circle: the least-squares plane of the rays, which stays
      // defined when the arc approaches a half circle.
      const Vector3d m = signed_toward_contacts(shape.ray_span.plane_normal, contacts);
      region.constraint = {m, -m};
      break;
    }
    case Relation::kH: {
      const Vector3d ray = mean_ray(rays);
      region.pure_detaching = {ray};
      const auto [u, v] = plane_basis(ray, contacts);
      region.constraint = {u, v};
      break;
    }
    case Relation::kI:
      region.constraint.assign(standard_basis().begin(), standard_basis().end());
      region.empty = true;
      break;
  }
  return region;
}

}  // namespace

char to_letter(Relation relation) {
  constexpr std::array<char, 10> kLetters = {'S', 'A', 'B', 'C', 'D', 'E', 'F', 'G', 'H', 'I'};
  return kLetters.at(static_cast<std::size_t>(relation));
}

std::optional<Relation> relation_from_letter(char letter) {
  for (Relation relation : kAllRelations) {
    if (to_letter(relation) == letter) {
      return relation;
    }
  }
  return std::nullopt;
}

Dof paper_dof(Relation relation) {
  switch (relation) {
    case Relation::kS:
      return {3, 0, 0};
    case Relation::kA:
      return {2, 1, 0};
    case Relation::kB:
      return {2, 0, 1};
    case Relation::kC:
      return {1, 2, 0};
    case Relation::kD:
      return {1, 1, 1};
    case Relation::kE:
      return {1, 0, 2};
    case Relation::kF:
      return {0, 3, 0};
    case Relation::kG:
      return {0, 2, 1};
    case Relation::kH:
      return {0, 1, 2};
    case Relation::kI:
      return {0, 0, 3};
  }
  throw std::invalid_argument("paper_dof: not a Relation");
}

Classification classify(std::span<const Eigen::Vector3d> normals, const ClassifierParams& params) {
  const double tolerance = params.angle_tolerance_rad;
  if (!(tolerance > 0.0 && tolerance <= kMaxAngleTolerance)) {
    throw std::invalid_argument(
        "relation_classifier::classify: angle_tolerance_rad must be in (0, 15 deg], got " +
        std::to_string(tolerance));
  }
  const double merge_cosine = std::cos(tolerance);
  const double sin_tolerance = std::sin(tolerance);

  // Left uninitialized on purpose: the arena writes before it reads.
  std::array<std::byte, kScratchBytes> scratch;  // NOLINT(cppcoreguidelines-pro-type-member-init)
  std::pmr::monotonic_buffer_resource arena(scratch.data(), scratch.size());

  // Distinct contact directions: patches with the same normal give one constraint (Sec. III-B-2).
  Groups contacts(&arena);
  contacts.reserve(normals.size());
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const Vector3d& n = normals[i];
    if (!n.allFinite()) {
      throw std::invalid_argument("relation_classifier::classify: normal " + std::to_string(i) +
                                  " is not finite");
    }
    const double length = n.norm();
    if (length < kMinNormalLength) {
      throw std::invalid_argument("relation_classifier::classify: normal " + std::to_string(i) +
                                  " has zero length");
    }
    add_to_groups(contacts, n / length, merge_cosine);
  }

  Groups rays(&arena);
  rays.reserve(8);
  const ConeShape shape = analyse_cone(contacts, merge_cosine, sin_tolerance, rays);
  const int cone_dim = shape.lineality_dim + shape.pointed_dim;

  Classification result;
  result.relation = relation_from_dimensions(shape.lineality_dim, cone_dim);
  result.dof = {shape.lineality_dim, shape.pointed_dim, 3 - cone_dim};
  result.region = make_region(result.relation, shape, rays, contacts);
  result.directions.reserve(contacts.size());
  for (const Group& c : contacts) {
    result.directions.push_back(c.mean);
  }
  return result;
}

}  // namespace apo::relation_classifier
