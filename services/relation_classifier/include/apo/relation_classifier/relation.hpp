#pragma once

#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace apo::relation_classifier {

/// The ten assembly relations of Ikeuchi & Suehiro, "Toward an Assembly Plan from Observation,
/// Part I" (1994), Sec. III-B and Fig. 8. Each names the shape of the admissible region
/// C = {dT : N_i . dT >= 0 for all i} of translations of the manipulated object:
///   S  no contact: all of R^3              A  a half-space (hemisphere)
///   B  a plane (great circle)              C  a wedge (crescent, biangular region)
///   D  a half-plane (half great circle)    E  a line (pair of poles)
///   F  a pointed 3-D cone (spherical polygon: triangle, tetragon, ...)
///   G  a pointed 2-D sector (arc of a great circle)
///   H  a single ray (one point)            I  only the origin (no admissible motion)
enum class Relation { kS, kA, kB, kC, kD, kE, kF, kG, kH, kI };

/// All ten relations in the order of Fig. 8 (S, A, ..., I).
inline constexpr Relation kAllRelations[] = {Relation::kS, Relation::kA, Relation::kB, Relation::kC,
                                             Relation::kD, Relation::kE, Relation::kF, Relation::kG,
                                             Relation::kH, Relation::kI};

/// The paper's letter: 'S', 'A', ..., 'I'.
char to_letter(Relation relation);

/// The relation named by an upper-case letter of the paper; std::nullopt for any other character.
std::optional<Relation> relation_from_letter(char letter);

/// Degrees of freedom of a relation (Fig. 8): the dimensions of the maintaining set (motions that
/// keep every contact), of the pure detaching set (admissible motions with no maintaining
/// component) and of the constrained set (directions in which no motion is admissible).
/// maintaining + detaching + constraining == 3.
struct Dof {
  int maintaining = 0;
  int detaching = 0;
  int constraining = 0;

  friend bool operator==(const Dof&, const Dof&) = default;
};

/// The three digits of Fig. 8: S 300, A 210, B 201, C 120, D 111, E 102, F 030, G 021, H 012,
/// I 003.
Dof paper_dof(Relation relation);

/// The admissible region C = L (+) P, decomposed into its lineality space L (the maintaining
/// motions, N_i . d = 0 for all i), its pointed part P = C n L^perp (the pure detaching motions)
/// and the constrained complement span(C)^perp. All vectors are unit length, in the frame of the
/// input normals. What each list holds, per relation:
///
///   maintaining (L):
///     S: the standard basis x, y, z (L = R^3).
///     A, B: an orthonormal basis u, v of the plane L; the maintaining great circle is
///           {cos(t) u + sin(t) v}.
///     C, D, E: the two opposite unit directions +e, -e of the line L: the two vertices of the
///           crescent (C), the two end points of the half great circle (D), the two poles (E).
///     F, G, H, I: empty.
///   pure_detaching (generators of P, the extreme rays of the pointed cone):
///     A: the contact normal N1 (P is the ray along N1).
///     C: the two boundary rays of the wedge, in L^perp. Each is perpendicular to one contact
///        normal; for perpendicular normals (a corner) they are N1 and N2, the ends of the arc
///        of Fig. 4(a).
///     D: the single ray in L^perp bisecting the half great circle (the third normal of Fig. 5(d)
///        when it is perpendicular to the opposing pair).
///     F: every extreme ray (vertex of the spherical triangle/tetragon/...), in no fixed order.
///     G: the two end points of the arc.
///     H: the single admissible ray.
///     S, B, E, I: empty.
///   constraint (span(C)^perp, the constrained directions):
///     B, D, G: the two opposite unit directions +a, -a of the constrained axis; +a is signed to
///           agree with the first contact direction that is near the axis (for B, +a is N1).
///     E, H: an orthonormal basis u, v of the constrained plane.
///     I: the standard basis x, y, z.
///     S, A, C, F: empty.
///   empty: true only for I (no nonzero admissible direction).
struct AdmissibleRegion {
  std::vector<Eigen::Vector3d> maintaining;
  std::vector<Eigen::Vector3d> pure_detaching;
  std::vector<Eigen::Vector3d> constraint;
  bool empty = false;
};

/// The result of classifying one set of contact normals.
struct Classification {
  Relation relation = Relation::kS;
  /// Derived from the region: maintaining = dim L, detaching = dim P, constraining =
  /// 3 - dim span(C). Always equals paper_dof(relation).
  Dof dof;
  AdmissibleRegion region;
  /// The distinct unit contact directions after merging directions closer than the tolerance
  /// (each is the normalized mean of its group), in order of first appearance.
  std::vector<Eigen::Vector3d> directions;
};

/// Tolerance of the geometric decisions. Directions closer than angle_tolerance_rad are merged;
/// a set of directions is taken as collinear/coplanar when each is within the tolerance of the
/// line/plane; a direction d satisfies N . d >= 0 when N . d >= -sin(angle_tolerance_rad).
/// The default (3 deg) tolerates 1 deg of noise on every normal: two noisy copies of one
/// direction can be 2 deg apart, and the intersection line of two noisy planes moves by up to
/// sqrt(2) deg, so a 2 deg tolerance would sit on the boundary. Must be in (0, 15 deg].
struct ClassifierParams {
  double angle_tolerance_rad = 3.0 * 3.14159265358979323846 / 180.0;
};

/// Classifies the assembly relation given by contact normals. Each normal belongs to one face
/// contact and points from the environmental surface toward the manipulated object, so that the
/// admissible translations are N . dT >= 0 (eq. (1) of the paper). Any number of normals, in any
/// order, repeated or not; they are normalized. An empty span is relation S.
/// Throws std::invalid_argument when a normal is not finite or has zero length (the message
/// names its index) or when the tolerance is out of range.
Classification classify(std::span<const Eigen::Vector3d> normals,
                        const ClassifierParams& params = {});

}  // namespace apo::relation_classifier
