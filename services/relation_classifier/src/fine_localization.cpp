#include "apo/relation_classifier/fine_localization.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "apo/relation_classifier/polygon.hpp"
#include "face_pair.hpp"

namespace apo::relation_classifier {
namespace {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::VectorXd;

Matrix3d exp_so3(const Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-15) {
    return Matrix3d::Identity();
  }
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Vector3d log_so3(const Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// The pose of a variable after its correction (w, v): rotated about its own origin, then moved.
Pose corrected(const Pose& X, const Vector3d& w, const Vector3d& v) {
  Pose out = Pose::Identity();
  out.linear() = exp_so3(w) * X.linear();
  out.translation() = X.translation() + v;
  return out;
}

// A contact prepared for the solver: the overlap vertices on the object's face (object frame)
// and the faces' planes in their objects' frames.
struct Prepared {
  ContactConstraint contact;
  std::vector<Vector3d> points_O;
  Vector3d normal_O = Vector3d::UnitZ();   // the object's face normal
  Vector3d normal_P = Vector3d::UnitZ();   // the partner face's normal, partner frame
  double offset_P = 0.0;                   // the partner plane: normal_P . p_P = offset_P
  int partner = -1;                        // the opposite contact of a clearance pair, or -1
};

// Signed distances of a contact's points from its partner plane at poses X.
void gaps(const Prepared& c, const std::vector<Pose>& X, std::vector<double>& out) {
  const Pose& X_WO = X[static_cast<std::size_t>(c.contact.object)];
  const Pose& X_WP = X[static_cast<std::size_t>(c.contact.other)];
  const Vector3d n_W = X_WP.linear() * c.normal_P;
  const double d_W = c.offset_P + n_W.dot(X_WP.translation());
  out.clear();
  for (const Vector3d& p_O : c.points_O) {
    out.push_back(n_W.dot(X_WO * p_O) - d_W);
  }
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) {
    s += x;
  }
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

Vector3d normal_mismatch(const Prepared& c, const std::vector<Pose>& X) {
  const Pose& X_WO = X[static_cast<std::size_t>(c.contact.object)];
  const Pose& X_WP = X[static_cast<std::size_t>(c.contact.other)];
  return X_WO.linear() * c.normal_O + X_WP.linear() * c.normal_P;
}

class Solver {
 public:
  Solver(const LocalizationProblem& problem, const FineLocalizationParams& params)
      : problem_(problem), params_(params) {
    check();
    for (std::size_t i = 0; i < problem.objects.size(); ++i) {
      if (problem.objects[i].variable) {
        slot_.push_back(static_cast<int>(i));
      }
    }
    index_of_.assign(problem.objects.size(), -1);
    for (std::size_t k = 0; k < slot_.size(); ++k) {
      index_of_[static_cast<std::size_t>(slot_[k])] = static_cast<int>(k);
    }
    X0_.reserve(problem.objects.size());
    for (const LocalizedObject& o : problem.objects) {
      X0_.push_back(o.X_WO);
    }
    prepare();
  }

  LocalizationResult solve() {
    const int n = static_cast<int>(6 * slot_.size());
    VectorXd x = VectorXd::Zero(n);
    LocalizationResult result;
    std::vector<Pose> X = poses(x);
    VectorXd r = residuals(x);
    double cost = r.squaredNorm();
    double lambda = 1e-6;
    if (n > 0) {
      MatrixXd J(r.size(), n);
      for (int it = 0; it < params_.max_iterations; ++it) {
        result.iterations = it + 1;
        jacobian(x, r, J);
        const MatrixXd H = J.transpose() * J;
        const VectorXd g = J.transpose() * r;
        bool improved = false;
        for (int tries = 0; tries < 12 && !improved; ++tries) {
          MatrixXd A = H;
          A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
          const VectorXd dx = A.ldlt().solve(-g);
          const VectorXd x_new = x + dx;
          const std::vector<Pose> X_new = poses(x_new);
          const VectorXd r_new = residuals(x_new);
          const double cost_new = r_new.squaredNorm();
          if (std::isfinite(cost_new) && cost_new <= cost) {
            // Steps below a nanometre (or a nanoradian) change nothing that matters.
            const bool small = dx.lpNorm<Eigen::Infinity>() < 1e-9 ||
                               cost - cost_new <= 1e-10 * (1.0 + cost);
            x = x_new;
            r = r_new;
            X = X_new;
            cost = cost_new;
            lambda = std::max(lambda / 10.0, 1e-12);
            improved = true;
            if (small) {
              result.converged = true;
            }
          } else {
            lambda *= 10.0;
          }
        }
        if (!improved) {
          result.converged = true;  // no step lowers the cost: a minimum within rounding
        }
        if (result.converged) {
          break;
        }
      }
    } else {
      result.converged = true;
    }
    result.X_WO = X;
    measure(X, result);
    result.deviation_cost = deviation(x).squaredNorm();
    return result;
  }

 private:
  void check() const {
    const std::size_t n = problem_.objects.size();
    for (std::size_t i = 0; i < n; ++i) {
      const LocalizedObject& o = problem_.objects[i];
      if (!o.shape) {
        throw std::invalid_argument("fine localization: object '" + o.instance_id +
                                    "' has no shape");
      }
      if (!is_finite(o.X_WO)) {
        throw std::invalid_argument("fine localization: object '" + o.instance_id +
                                    "' has a non-finite pose");
      }
      if (o.parent >= 0) {
        if (static_cast<std::size_t>(o.parent) >= n ||
            !problem_.objects[static_cast<std::size_t>(o.parent)].variable || !o.variable) {
          throw std::invalid_argument("fine localization: object '" + o.instance_id +
                                      "' depends on an object that is not solved with it");
        }
        // Walk the parents: a cycle would make every deviation relative to itself.
        std::string chain = o.instance_id;
        int p = o.parent;
        for (std::size_t steps = 0; p >= 0; ++steps) {
          chain += " -> " + problem_.objects[static_cast<std::size_t>(p)].instance_id;
          if (static_cast<std::size_t>(p) == i || steps > n) {
            throw std::invalid_argument("fine localization: dependency cycle " + chain);
          }
          p = problem_.objects[static_cast<std::size_t>(p)].parent;
        }
      }
    }
    for (const ContactConstraint& c : problem_.contacts) {
      const auto in_range = [&](int object, int face) {
        return object >= 0 && static_cast<std::size_t>(object) < n && face >= 0 &&
               static_cast<std::size_t>(face) <
                   problem_.objects[static_cast<std::size_t>(object)].shape->shape().faces.size();
      };
      if (!in_range(c.object, c.face) || !in_range(c.other, c.other_face) ||
          c.object == c.other) {
        throw std::invalid_argument("fine localization: contact of object " +
                                    std::to_string(c.object) + " face " + std::to_string(c.face) +
                                    " with object " + std::to_string(c.other) + " face " +
                                    std::to_string(c.other_face) + " is out of range");
      }
    }
  }

  void prepare() {
    for (const ContactConstraint& c : problem_.contacts) {
      const LocalizedObject& o = problem_.objects[static_cast<std::size_t>(c.object)];
      const LocalizedObject& p = problem_.objects[static_cast<std::size_t>(c.other)];
      Prepared q;
      q.contact = c;
      q.points_O = overlap_vertices_O(*o.shape, o.X_WO, c.face, *p.shape, p.X_WO, c.other_face);
      const Face& face = o.shape->shape().faces[static_cast<std::size_t>(c.face)];
      const Face& partner = p.shape->shape().faces[static_cast<std::size_t>(c.other_face)];
      q.normal_O = face.normal_O;
      q.normal_P = partner.normal_O;
      q.offset_P = partner.offset_m;
      for (const Vector3d& p_O : q.points_O) {
        if (!p_O.allFinite()) {
          throw std::invalid_argument("fine localization: the overlap of '" + o.instance_id +
                                      "' face " + o.shape->shape().face_label(c.face) + " with '" +
                                      p.instance_id + "' face " +
                                      p.shape->shape().face_label(c.other_face) +
                                      " has a non-finite vertex");
        }
      }
      contacts_.push_back(std::move(q));
    }
    // Clearance pairs: two contacts of one object whose partner normals face each other; a
    // partner on the same object first, else the nearest plane.
    const double cos_pair = std::cos(params_.pair_angle_rad);
    for (std::size_t i = 0; i < contacts_.size(); ++i) {
      if (contacts_[i].partner >= 0 || contacts_[i].points_O.empty()) {
        continue;
      }
      const Vector3d n_i = X0_[static_cast<std::size_t>(contacts_[i].contact.other)].linear() *
                           contacts_[i].normal_P;
      int best = -1;
      double best_score = std::numeric_limits<double>::infinity();
      for (std::size_t j = i + 1; j < contacts_.size(); ++j) {
        const Prepared& c = contacts_[j];
        if (c.partner >= 0 || c.points_O.empty() || c.contact.object != contacts_[i].contact.object ||
            c.contact.face == contacts_[i].contact.face) {
          continue;
        }
        const Vector3d n_j = X0_[static_cast<std::size_t>(c.contact.other)].linear() * c.normal_P;
        if (n_i.dot(n_j) > -cos_pair) {
          continue;
        }
        std::vector<double> g;
        gaps(c, X0_, g);
        const double same_object = c.contact.other == contacts_[i].contact.other ? 0.0 : 1.0;
        const double score = same_object * 1e3 + std::abs(mean(g));
        if (score < best_score) {
          best_score = score;
          best = static_cast<int>(j);
        }
      }
      if (best >= 0) {
        contacts_[i].partner = best;
        contacts_[static_cast<std::size_t>(best)].partner = static_cast<int>(i);
      }
    }
  }

  std::vector<Pose> poses(const VectorXd& x) const {
    std::vector<Pose> X = X0_;
    for (std::size_t k = 0; k < slot_.size(); ++k) {
      const auto i = static_cast<std::size_t>(slot_[k]);
      X[i] = corrected(X0_[i], x.segment<3>(static_cast<int>(6 * k)),
                       x.segment<3>(static_cast<int>(6 * k + 3)));
    }
    return X;
  }

  // The soft terms: each variable's deviation from its observation, relative to its parent's
  // correction (moving the parent moves it along at no cost).
  VectorXd deviation(const VectorXd& x) const {
    VectorXd r(static_cast<int>(6 * slot_.size()));
    for (std::size_t k = 0; k < slot_.size(); ++k) {
      const LocalizedObject& o = problem_.objects[static_cast<std::size_t>(slot_[k])];
      const Vector3d w = x.segment<3>(static_cast<int>(6 * k));
      const Vector3d v = x.segment<3>(static_cast<int>(6 * k + 3));
      Matrix3d dR_parent = Matrix3d::Identity();
      Vector3d carried = o.X_WO.translation();
      if (o.parent >= 0) {
        const auto p = static_cast<std::size_t>(index_of_[static_cast<std::size_t>(o.parent)]);
        const Vector3d wp = x.segment<3>(static_cast<int>(6 * p));
        const Vector3d vp = x.segment<3>(static_cast<int>(6 * p + 3));
        const Vector3d c_p = problem_.objects[static_cast<std::size_t>(o.parent)].X_WO.translation();
        dR_parent = exp_so3(wp);
        carried = dR_parent * (o.X_WO.translation() - c_p) + c_p + vp;
      }
      r.segment<3>(static_cast<int>(6 * k)) =
          log_so3(dR_parent.transpose() * exp_so3(w)) / params_.observation_sigma_rad;
      r.segment<3>(static_cast<int>(6 * k + 3)) =
          (o.X_WO.translation() + v - carried) / params_.observation_sigma_m;
    }
    return r;
  }

  VectorXd residuals(const std::vector<Pose>& X) const {
    std::vector<double> r;
    r.reserve(8 * contacts_.size() + 6 * slot_.size());
    std::vector<double> g;
    std::vector<double> g_partner;
    const double wd = 1.0 / params_.constraint_sigma_m;
    const double wa = 1.0 / params_.constraint_sigma_rad;
    for (std::size_t i = 0; i < contacts_.size(); ++i) {
      const Prepared& c = contacts_[i];
      const Vector3d dn = normal_mismatch(c, X);
      r.push_back(wa * dn.x());
      r.push_back(wa * dn.y());
      r.push_back(wa * dn.z());
      if (c.points_O.empty()) {
        continue;
      }
      gaps(c, X, g);
      const double m = mean(g);
      for (double gi : g) {
        r.push_back(wd * (gi - m));  // flat on the plane
      }
      if (c.partner < 0) {
        r.push_back(wd * m * std::sqrt(static_cast<double>(g.size())));  // on the plane
      } else {
        if (static_cast<std::size_t>(c.partner) > i) {
          gaps(contacts_[static_cast<std::size_t>(c.partner)], X, g_partner);
          // In the middle of the clearance: equal gaps on both sides.
          r.push_back(wd * (m - mean(g_partner)) *
                      std::sqrt(0.5 * static_cast<double>(g.size() + g_partner.size())));
        }
        // And never inside a wall: a clearance observed too narrow pushes the walls apart.
        r.push_back(wd * std::min(0.0, m) * std::sqrt(static_cast<double>(g.size())));
      }
    }
    VectorXd out(static_cast<int>(r.size() + 6 * slot_.size()));
    for (std::size_t i = 0; i < r.size(); ++i) {
      out[static_cast<int>(i)] = r[i];
    }
    return out;
  }

  VectorXd residuals(const VectorXd& x) const {
    VectorXd r = residuals(poses(x));
    r.tail(static_cast<int>(6 * slot_.size())) = deviation(x);
    return r;
  }

  void jacobian(const VectorXd& x, VectorXd& r, MatrixXd& J) const {
    r = residuals(x);
    constexpr double kStep = 1e-8;
    for (int j = 0; j < x.size(); ++j) {
      VectorXd xp = x;
      xp[j] += kStep;
      J.col(j) = (residuals(xp) - r) / kStep;
    }
  }

  void measure(const std::vector<Pose>& X, LocalizationResult& result) const {
    std::vector<double> g;
    std::vector<double> g_partner;
    for (const Prepared& c : contacts_) {
      ContactResidual out;
      out.contact = c.contact;
      const Vector3d n_O = X[static_cast<std::size_t>(c.contact.object)].linear() * c.normal_O;
      const Vector3d n_P = X[static_cast<std::size_t>(c.contact.other)].linear() * c.normal_P;
      out.angle_rad = std::acos(std::clamp(-n_O.dot(n_P), -1.0, 1.0));
      if (!c.points_O.empty()) {
        gaps(c, X, g);
        const double m = mean(g);
        out.gap_m = m;
        double flat = 0.0;
        for (double gi : g) {
          flat = std::max(flat, std::abs(gi - m));
        }
        if (c.partner >= 0) {
          gaps(contacts_[static_cast<std::size_t>(c.partner)], X, g_partner);
          out.paired = true;
          out.distance_m = std::max(flat, 0.5 * std::abs(m - mean(g_partner)));
        } else {
          out.distance_m = std::max(flat, std::abs(m));
        }
      }
      result.max_distance_m = std::max(result.max_distance_m, out.distance_m);
      result.max_angle_rad = std::max(result.max_angle_rad, out.angle_rad);
      result.residuals.push_back(out);
    }
  }

  const LocalizationProblem& problem_;
  const FineLocalizationParams& params_;
  std::vector<int> slot_;      // object index of each variable
  std::vector<int> index_of_;  // variable index of each object, or -1
  std::vector<Pose> X0_;
  std::vector<Prepared> contacts_;
};

}  // namespace

std::vector<Vector3d> overlap_vertices_O(const ContactShape& shape, const Pose& X_WO, int face,
                                         const ContactShape& other, const Pose& X_WP,
                                         int other_face) {
  const FacePolygon f = shape.shape().face_in_world(face, X_WO);
  const FacePolygon p = other.shape().face_in_world(other_face, X_WP);
  const detail::PlaneFrame frame = detail::plane_frame(p);
  std::vector<detail::Triangle2> mine;
  std::vector<detail::Triangle2> theirs;
  detail::project_triangles(f, shape.triangles(face), frame, mine);
  detail::project_triangles(p, other.triangles(other_face), frame, theirs);
  std::vector<Vector2d> points;
  Polygon2 clipped;
  for (const detail::Triangle2& a : mine) {
    for (const detail::Triangle2& b : theirs) {
      if (!detail::bounds_overlap(a, b)) {
        continue;
      }
      clip_convex(a, b, clipped);
      if (clipped.size() >= 3 && std::abs(signed_area(clipped)) > 1e-12) {
        points.insert(points.end(), clipped.begin(), clipped.end());
      }
    }
  }
  // The hull of the pieces' corners: the extreme points are what pins the face to the plane.
  const Polygon2 hull = convex_hull_2d(std::move(points));
  std::vector<Vector3d> out;
  if (hull.size() < 3) {
    return out;
  }
  const double along = f.normal_W.dot(p.normal_W);
  const Pose X_OW = X_WO.inverse();
  for (const Vector2d& q : hull) {
    const Vector3d on_partner = frame.lift(q);
    // Back along the partner's normal onto the face's own plane.
    const double s = (f.offset_m - f.normal_W.dot(on_partner)) / along;
    out.push_back(X_OW * (on_partner + s * p.normal_W));
  }
  return out;
}

LocalizationResult localize(const LocalizationProblem& problem,
                            const FineLocalizationParams& params) {
  return Solver(problem, params).solve();
}

}  // namespace apo::relation_classifier
