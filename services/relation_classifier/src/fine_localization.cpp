#include "apo/relation_classifier/fine_localization.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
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
using Vector6d = Eigen::Matrix<double, 6, 1>;
// A gap's derivative by the steps (w, v) of the object and of the partner.
using Gradient = Eigen::Matrix<double, 12, 1>;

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

Matrix3d skew(const Vector3d& a) {
  Matrix3d S;
  S << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return S;
}

// The inverse left Jacobian of SO(3): log(exp(d) exp(phi)) = phi + Jl^-1(phi) d + O(|d|^2).
Matrix3d left_jacobian_inverse(const Vector3d& phi) {
  const double angle = phi.norm();
  // 1/a^2 - (1 + cos a) / (2 a sin a), by its series where the closed form cancels.
  const double c = angle < 1e-3 ? 1.0 / 12.0 + angle * angle / 720.0
                                : 1.0 / (angle * angle) -
                                      (1.0 + std::cos(angle)) / (2.0 * angle * std::sin(angle));
  const Matrix3d S = skew(phi);
  return Matrix3d::Identity() - 0.5 * S + c * S * S;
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
  int first_point = 0;                     // index of points_O[0] among all contacts' points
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

// The solver works on the current poses: a step (w, v) of a variable turns it about its own
// origin and moves it, R <- exp(w) R, t <- t + v, and the Jacobian is taken at the zero step, so
// every derivative is a cross product at the current poses. The soft terms are still measured
// from the original poses, so the minimum is that of the total correction.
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
    start_ = X0_;
    if (!problem.start.empty()) {
      for (const int k : slot_) {
        start_[static_cast<std::size_t>(k)] = problem.start[static_cast<std::size_t>(k)];
      }
    }
    prepare();
  }

  LocalizationResult solve() {
    const int n = static_cast<int>(6 * slot_.size());
    LocalizationResult result;
    std::vector<Pose> X = start_;
    VectorXd r(rows_);
    evaluate(X, r, nullptr);
    double cost = r.squaredNorm();
    double lambda = 1e-6;
    if (n > 0) {
      Normal normal{MatrixXd(n, n), VectorXd(n)};
      MatrixXd A(n, n);
      VectorXd dx(n);
      VectorXd r_new(rows_);
      std::vector<Pose> X_new = X;
      Eigen::LDLT<MatrixXd> ldlt(n);
      for (int it = 0; it < params_.max_iterations; ++it) {
        result.iterations = it + 1;
        evaluate(X, r, &normal);
        const MatrixXd& H = normal.H;
        bool improved = false;
        for (int tries = 0; tries < 12 && !improved; ++tries) {
          A = H;
          A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
          dx = ldlt.compute(A).solve(-normal.g);
          step(X, dx, X_new);
          evaluate(X_new, r_new, nullptr);
          const double cost_new = r_new.squaredNorm();
          if (std::isfinite(cost_new) && cost_new <= cost) {
            // Steps below a nanometre (or a nanoradian) change nothing that matters.
            const bool small = dx.lpNorm<Eigen::Infinity>() < 1e-9 ||
                               cost - cost_new <= 1e-10 * (1.0 + cost);
            X.swap(X_new);
            r.swap(r_new);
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
    measure(X, result);
    result.deviation_cost = r.tail(static_cast<int>(6 * slot_.size())).squaredNorm();
    result.X_WO = std::move(X);
    return result;
  }

 private:
  void check() const {
    const std::size_t n = problem_.objects.size();
    if (!problem_.start.empty() && problem_.start.size() != n) {
      throw std::invalid_argument("fine localization: " + std::to_string(problem_.start.size()) +
                                  " start poses for " + std::to_string(n) + " objects");
    }
    for (std::size_t i = 0; i < problem_.start.size(); ++i) {
      if (!is_finite(problem_.start[i])) {
        throw std::invalid_argument("fine localization: object '" +
                                    problem_.objects[i].instance_id +
                                    "' has a non-finite start pose");
      }
    }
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
    int points = 0;
    for (const ContactConstraint& c : problem_.contacts) {
      const LocalizedObject& o = problem_.objects[static_cast<std::size_t>(c.object)];
      const LocalizedObject& p = problem_.objects[static_cast<std::size_t>(c.other)];
      Prepared q;
      q.contact = c;
      q.points_O =
          overlap_vertices_O(*o.shape, start_[static_cast<std::size_t>(c.object)], c.face,
                             *p.shape, start_[static_cast<std::size_t>(c.other)], c.other_face);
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
      q.first_point = points;
      points += static_cast<int>(q.points_O.size());
      contacts_.push_back(std::move(q));
    }
    // Clearance pairs: two contacts of one object whose partner normals face each other; a
    // partner on the same object first, else the nearest plane.
    const double cos_pair = std::cos(params_.pair_angle_rad);
    for (std::size_t i = 0; i < contacts_.size(); ++i) {
      if (contacts_[i].partner >= 0 || contacts_[i].points_O.empty() || keep_out(contacts_[i])) {
        continue;
      }
      const Vector3d n_i = X0_[static_cast<std::size_t>(contacts_[i].contact.other)].linear() *
                           contacts_[i].normal_P;
      int best = -1;
      double best_score = std::numeric_limits<double>::infinity();
      for (std::size_t j = i + 1; j < contacts_.size(); ++j) {
        const Prepared& c = contacts_[j];
        if (c.partner >= 0 || c.points_O.empty() || keep_out(c) ||
            c.contact.object != contacts_[i].contact.object ||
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
    // The rows, in the order evaluate() writes them: per contact the normal mismatch, then with
    // an overlap the flatness, and the plane term or the pair's centring (once) and its hinge;
    // per keep-out constraint a hinge per point; then the soft terms.
    rows_ = 0;
    for (std::size_t i = 0; i < contacts_.size(); ++i) {
      const Prepared& c = contacts_[i];
      if (keep_out(c)) {
        rows_ += static_cast<int>(c.points_O.size());
        continue;
      }
      rows_ += 3;
      if (!c.points_O.empty()) {
        rows_ += static_cast<int>(c.points_O.size()) + 1;
        if (c.partner > static_cast<int>(i)) {
          rows_ += 1;
        }
      }
    }
    rows_ += static_cast<int>(6 * slot_.size());
    gap_.resize(static_cast<std::size_t>(points));
    gap_d_.resize(12, points);
    mean_.resize(contacts_.size());
    mean_d_.resize(12, static_cast<int>(contacts_.size()));
  }

  // The poses after step dx from X.
  void step(const std::vector<Pose>& X, const VectorXd& dx, std::vector<Pose>& out) const {
    out = X;
    for (std::size_t k = 0; k < slot_.size(); ++k) {
      Pose& Y = out[static_cast<std::size_t>(slot_[k])];
      Y.linear() = exp_so3(dx.segment<3>(static_cast<int>(6 * k))) * Y.linear();
      Y.translation() += dx.segment<3>(static_cast<int>(6 * k + 3));
    }
  }

  // J^T J and J^T r of the residuals r with Jacobian J by the step, built row by row: a row
  // depends on two or three objects, so most of J would be zeros.
  struct Normal {
    MatrixXd H;
    VectorXd g;
  };

  // The derivative of `Rows` residual rows by the step of object `object`.
  template <int Rows>
  struct Derivative {
    int object;
    Eigen::Matrix<double, Rows, 6> d;
  };

  // Adds rows r with derivatives `terms` to `normal`; objects that are not variables have no
  // columns. Terms may name one object twice (both walls of a clearance on one object).
  template <int Rows>
  void add(Normal& normal, const Eigen::Matrix<double, Rows, 1>& r,
           std::initializer_list<Derivative<Rows>> terms) const {
    for (const Derivative<Rows>& a : terms) {
      const int i = index_of_[static_cast<std::size_t>(a.object)];
      if (i < 0) {
        continue;
      }
      normal.g.segment<6>(6 * i).noalias() += a.d.transpose() * r;
      for (const Derivative<Rows>& b : terms) {
        const int j = index_of_[static_cast<std::size_t>(b.object)];
        if (j >= 0) {
          normal.H.block<6, 6>(6 * i, 6 * j).noalias() += a.d.transpose() * b.d;
        }
      }
    }
  }

  void add(Normal& normal, double r, std::initializer_list<Derivative<1>> terms) const {
    add<1>(normal, Eigen::Matrix<double, 1, 1>(r), terms);
  }

  // The residuals r at poses X and, unless `normal` is null, the normal equations of their
  // linearization in the step.
  void evaluate(const std::vector<Pose>& X, VectorXd& r, Normal* normal) {
    if (normal != nullptr) {
      normal->H.setZero();
      normal->g.setZero();
    }
    // The gaps, their means and their derivatives by (w_o, v_o, w_P, v_P) first: a clearance
    // pair's centring term needs the later contact's mean.
    for (std::size_t i = 0; i < contacts_.size(); ++i) {
      const Prepared& c = contacts_[i];
      if (c.points_O.empty()) {
        continue;
      }
      const Pose& X_WO = X[static_cast<std::size_t>(c.contact.object)];
      const Pose& X_WP = X[static_cast<std::size_t>(c.contact.other)];
      const Vector3d n_W = X_WP.linear() * c.normal_P;
      const Vector3d& t_P = X_WP.translation();
      double sum = 0.0;
      Gradient sum_d = Gradient::Zero();
      for (std::size_t k = 0; k < c.points_O.size(); ++k) {
        const int at = c.first_point + static_cast<int>(k);
        const Vector3d q = X_WO.linear() * c.points_O[k];   // the point about the object's origin
        const Vector3d p_P = q + X_WO.translation() - t_P;  // and about the partner's
        const double g = n_W.dot(p_P) - c.offset_P;
        gap_[static_cast<std::size_t>(at)] = g;
        sum += g;
        if (normal != nullptr) {
          // The point turns with the object (w x q), the normal with the partner (w x n_W).
          auto d = gap_d_.col(at);
          d.segment<3>(0) = q.cross(n_W);
          d.segment<3>(3) = n_W;
          d.segment<3>(6) = n_W.cross(p_P);
          d.segment<3>(9) = -n_W;
          sum_d += d;
        }
      }
      const double count = static_cast<double>(c.points_O.size());
      mean_[i] = sum / count;
      if (normal != nullptr) {
        mean_d_.col(static_cast<int>(i)) = sum_d / count;
      }
    }
    const double wd = 1.0 / params_.constraint_sigma_m;
    const double wa = 1.0 / params_.constraint_sigma_rad;
    int row = 0;
    for (std::size_t i = 0; i < contacts_.size(); ++i) {
      const Prepared& c = contacts_[i];
      const int o = c.contact.object;
      const int p = c.contact.other;
      if (keep_out(c)) {
        // No point inside the partner's plane; outside, the term and its derivative are zero.
        for (std::size_t k = 0; k < c.points_O.size(); ++k) {
          const int at = c.first_point + static_cast<int>(k);
          const double g = gap_[static_cast<std::size_t>(at)];
          r[row] = wd * std::min(0.0, g);
          if (normal != nullptr && g < 0.0) {
            const Gradient d = wd * gap_d_.col(at);
            add(*normal, r[row], {{o, d.head<6>().transpose()}, {p, d.tail<6>().transpose()}});
          }
          ++row;
        }
        continue;
      }
      const Vector3d n_O = X[static_cast<std::size_t>(o)].linear() * c.normal_O;
      const Vector3d n_P = X[static_cast<std::size_t>(p)].linear() * c.normal_P;
      const Vector3d dn = wa * (n_O + n_P);
      r.segment<3>(row) = dn;
      row += 3;
      if (normal != nullptr) {
        // d(R n)/dw = -[R n]x.
        Derivative<3> d_O{o, Eigen::Matrix<double, 3, 6>::Zero()};
        Derivative<3> d_P{p, Eigen::Matrix<double, 3, 6>::Zero()};
        d_O.d.leftCols<3>() = -wa * skew(n_O);
        d_P.d.leftCols<3>() = -wa * skew(n_P);
        add<3>(*normal, dn, {d_O, d_P});
      }
      if (c.points_O.empty()) {
        continue;
      }
      const double m = mean_[i];
      const auto m_d = mean_d_.col(static_cast<int>(i));
      for (std::size_t k = 0; k < c.points_O.size(); ++k) {
        const int at = c.first_point + static_cast<int>(k);
        r[row] = wd * (gap_[static_cast<std::size_t>(at)] - m);  // flat on the plane
        if (normal != nullptr) {
          const Gradient d = wd * (gap_d_.col(at) - m_d);
          add(*normal, r[row], {{o, d.head<6>().transpose()}, {p, d.tail<6>().transpose()}});
        }
        ++row;
      }
      const double root = std::sqrt(static_cast<double>(c.points_O.size()));
      if (c.partner < 0) {
        r[row] = wd * root * m;  // on the plane
        if (normal != nullptr) {
          add(*normal, r[row],
              {{o, wd * root * m_d.head<6>().transpose()},
               {p, wd * root * m_d.tail<6>().transpose()}});
        }
        ++row;
        continue;
      }
      if (c.partner > static_cast<int>(i)) {
        // In the middle of the clearance: equal gaps on both sides.
        const Prepared& other = contacts_[static_cast<std::size_t>(c.partner)];
        const double w =
            wd * std::sqrt(0.5 * static_cast<double>(c.points_O.size() + other.points_O.size()));
        r[row] = w * (m - mean_[static_cast<std::size_t>(c.partner)]);
        if (normal != nullptr) {
          const auto o_d = mean_d_.col(c.partner);
          add(*normal, r[row],
              {{o, w * (m_d.head<6>() - o_d.head<6>()).transpose()},
               {p, w * m_d.tail<6>().transpose()},
               {other.contact.other, -w * o_d.tail<6>().transpose()}});
        }
        ++row;
      }
      // And never inside a wall: a clearance observed too narrow pushes the walls apart. Outside
      // (m > 0) the term is zero nearby, so is its derivative.
      r[row] = wd * root * std::min(0.0, m);
      if (normal != nullptr && m < 0.0) {
        add(*normal, r[row],
            {{o, wd * root * m_d.head<6>().transpose()},
             {p, wd * root * m_d.tail<6>().transpose()}});
      }
      ++row;
    }
    deviation(X, row, r, normal);
  }

  // The soft terms from row `row` on: each variable's deviation from its observation, relative
  // to its parent's correction (moving the parent moves it along at no cost).
  void deviation(const std::vector<Pose>& X, int row, VectorXd& r, Normal* normal) const {
    const double wr = 1.0 / params_.observation_sigma_rad;
    const double wt = 1.0 / params_.observation_sigma_m;
    for (std::size_t k = 0; k < slot_.size(); ++k, row += 6) {
      const auto i = static_cast<std::size_t>(slot_[k]);
      const int parent = problem_.objects[i].parent;
      Matrix3d dR_parent = Matrix3d::Identity();
      Vector3d carried = X0_[i].translation();
      Vector3d lever = Vector3d::Zero();
      if (parent >= 0) {
        const auto p = static_cast<std::size_t>(parent);
        dR_parent = X[p].linear() * X0_[p].linear().transpose();
        lever = dR_parent * (X0_[i].translation() - X0_[p].translation());
        carried = lever + X[p].translation();
      }
      const Vector3d phi =
          log_so3(dR_parent.transpose() * X[i].linear() * X0_[i].linear().transpose());
      Vector6d dev;
      dev << wr * phi, wt * (X[i].translation() - carried);
      r.segment<6>(row) = dev;
      if (normal == nullptr) {
        continue;
      }
      // A turn w of the object changes the relative rotation by exp(dR^T w) on the left, a turn
      // of the parent by exp(-dR^T w); the parent's turn swings the lever arm too.
      const Matrix3d d_phi = wr * left_jacobian_inverse(phi) * dR_parent.transpose();
      Derivative<6> d_o{static_cast<int>(i), Eigen::Matrix<double, 6, 6>::Zero()};
      d_o.d.topLeftCorner<3, 3>() = d_phi;
      d_o.d.bottomRightCorner<3, 3>() = wt * Matrix3d::Identity();
      if (parent < 0) {
        add<6>(*normal, dev, {d_o});
        continue;
      }
      Derivative<6> d_p{parent, Eigen::Matrix<double, 6, 6>::Zero()};
      d_p.d.topLeftCorner<3, 3>() = -d_phi;
      d_p.d.bottomLeftCorner<3, 3>() = wt * skew(lever);
      d_p.d.bottomRightCorner<3, 3>() = -wt * Matrix3d::Identity();
      add<6>(*normal, dev, {d_o, d_p});
    }
  }

  void measure(const std::vector<Pose>& X, LocalizationResult& result) const {
    std::vector<double> g;
    std::vector<double> g_partner;
    for (const Prepared& c : contacts_) {
      ContactResidual out;
      out.contact = c.contact;
      if (keep_out(c)) {
        // How deep the deepest point lies inside the partner's plane.
        gaps(c, X, g);
        out.gap_m = g.empty() ? 0.0 : *std::min_element(g.begin(), g.end());
        out.distance_m = std::max(0.0, -out.gap_m);
        result.max_distance_m = std::max(result.max_distance_m, out.distance_m);
        result.residuals.push_back(out);
        continue;
      }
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

  static bool keep_out(const Prepared& c) { return c.contact.kind == ContactKind::kKeepOut; }

  const LocalizationProblem& problem_;
  const FineLocalizationParams& params_;
  std::vector<int> slot_;      // object index of each variable
  std::vector<int> index_of_;  // variable index of each object, or -1
  std::vector<Pose> X0_;     // the observations the deviations are measured from
  std::vector<Pose> start_;  // where the solve starts
  std::vector<Prepared> contacts_;
  int rows_ = 0;
  // evaluate()'s work space: each overlap point's gap and its derivative, each contact's mean.
  std::vector<double> gap_;
  MatrixXd gap_d_;
  std::vector<double> mean_;
  MatrixXd mean_d_;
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
