#include "apo/relation_classifier/contacts.hpp"

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/relation_classifier/identification.hpp"
#include "scenes.hpp"

namespace apo::relation_classifier {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes
using Eigen::Vector3d;

const Polyhedron& model_shape(const std::string& model) { return shapes().find(model)->shape(); }

std::string face_name(const std::string& model, int face) {
  return model_shape(model).faces.at(static_cast<std::size_t>(face)).name;
}

std::vector<ContactPair> contacts_of(const WorldModel& w, const ContactParams& params = {}) {
  const Scene scene = make_scene(w, *w.manipulated_instance_id, shapes());
  return find_contacts(*scene.shape, scene.X_WO, scene.environment, params);
}

double total_area(const std::vector<ContactPair>& contacts) {
  double a = 0.0;
  for (const ContactPair& c : contacts) {
    a += c.overlap_area_m2;
  }
  return a;
}

TEST(relation_contacts, CastleOnTableTouchesWithItsBottom) {
  const auto contacts = contacts_of(castle_on_table());
  ASSERT_EQ(contacts.size(), 1u);
  const ContactPair& c = contacts[0];
  EXPECT_EQ(face_name("castle", c.manipulated_face), "bottom");
  EXPECT_EQ(c.environment_instance_id, "work-table");
  EXPECT_EQ(face_name("work_table", c.environment_face), "top");
  EXPECT_TRUE(c.normal_W.isApprox(Vector3d::UnitZ(), 1e-12));  // environment -> object
  EXPECT_NEAR(c.overlap_area_m2, 0.10 * 0.06, 1e-12);
}

TEST(relation_contacts, TouchingAlongAnEdgeIsNoContact) {
  // The block centred on the castle spans x in [-3, 3] cm: it lies on the centre merlon
  // (x in [-1, 1] cm, minus the block's hole) and only touches the outer merlons' edges.
  const WorldModel w = world({table(), object("castle-1", "castle", at(0, 0, 0.04)),
                              object("block-1", "block", at(0, 0, 0.10))},
                             "block-1");
  const auto contacts = contacts_of(w);
  ASSERT_FALSE(contacts.empty());
  for (const ContactPair& c : contacts) {
    EXPECT_EQ(c.environment_instance_id, "castle-1");
    EXPECT_EQ(face_name("castle", c.environment_face), "merlon_center_top");
  }
  EXPECT_NEAR(total_area(contacts), 0.02 * 0.06 - 0.02 * 0.02, 1e-12);
}

TEST(relation_contacts, BlockOnCastleLiesOnTwoMerlons) {
  const auto contacts = contacts_of(block_on_castle());
  std::vector<std::string> faces;
  for (const ContactPair& c : contacts) {
    faces.push_back(face_name("castle", c.environment_face));
    EXPECT_TRUE(c.normal_W.isApprox(Vector3d::UnitZ(), 1e-12));
  }
  EXPECT_NE(std::find(faces.begin(), faces.end(), "merlon_center_top"), faces.end());
  EXPECT_NE(std::find(faces.begin(), faces.end(), "merlon_right_top"), faces.end());
  EXPECT_NEAR(total_area(contacts), 2 * 0.02 * 0.06, 1e-12);
}

TEST(relation_contacts, NonConvexCastleFrontAgainstAPlate) {
  // A plate whose +y face is the plane of the castle's crenellated front (y = -0.03).
  const auto front_area = [](double plate_top_z) {
    const WorldModel w =
        world({table(), object("plate-1", "plate", at(0, -0.04, plate_top_z - 0.1)),
               object("castle-1", "castle", at(0, 0, 0.04))},
              "castle-1");
    double area = 0.0;
    for (const ContactPair& c : contacts_of(w)) {
      if (c.environment_instance_id == "plate-1") {
        EXPECT_EQ(face_name("castle", c.manipulated_face), "front");
        EXPECT_TRUE(c.normal_W.isApprox(Vector3d::UnitY(), 1e-12));
        area += c.overlap_area_m2;
      }
    }
    return area;
  };
  EXPECT_NEAR(front_area(0.10), 0.0072, 1e-12);  // the whole front: 80 - 2 x 4 cm^2
  EXPECT_NEAR(front_area(0.07), 0.0066, 1e-12);  // 10 x 6 below the crenels + 3 merlons x 2 x 1
  EXPECT_NEAR(front_area(0.065), 0.0063, 1e-12);
}

TEST(relation_contacts, StickInHoleTouchesTheFourHoleFaces) {
  const auto contacts = contacts_of(stick_into_block());
  ASSERT_EQ(contacts.size(), 4u);
  for (const ContactPair& c : contacts) {
    EXPECT_EQ(face_name("block", c.environment_face).substr(0, 5), "hole_");
    EXPECT_NEAR(c.overlap_area_m2, 0.0196 * 0.03, 1e-12);
  }
}

TEST(relation_contacts, DistanceTolerance) {
  const auto count_at = [](double z) {
    return contacts_of(
               world({table(), object("castle-1", "castle", at(0, 0, 0.04 + z))}, "castle-1"))
        .size();
  };
  EXPECT_EQ(count_at(0.0008), 1u);
  EXPECT_EQ(count_at(-0.0008), 1u);
  EXPECT_EQ(count_at(0.0015), 0u);
  ContactParams loose;
  loose.distance_tolerance_m = 0.002;
  EXPECT_EQ(contacts_of(
                world({table(), object("castle-1", "castle", at(0, 0, 0.0415))}, "castle-1"), loose)
                .size(),
            1u);
}

TEST(relation_contacts, AngleTolerance) {
  // The stick standing on the table, tilted about x around the centre of its bottom face.
  const auto count_at = [](double tilt_deg) {
    const Pose X_WO = make_pose_rpy({0, 0, 0}, tilt_deg * kPi / 180.0, 0, 0) *
                      make_pose_rpy({0, 0, 0.05}, 0, 0, 0);
    return contacts_of(world({table(), object("stick-1", "stick", X_WO)}, "stick-1")).size();
  };
  EXPECT_EQ(count_at(1.5), 1u);
  EXPECT_EQ(count_at(2.5), 0u);
}

TEST(relation_contacts, BroadphaseMatchesBruteForceInALargeScene) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coordinate(-1.0, 1.0);
  std::vector<EnvironmentObject> objects;
  objects.reserve(1003);
  const auto cube = shapes().find("cube");
  for (int i = 0; i < 1000; ++i) {
    // Cubes on a 4 cm lattice, so that some touch the probe face to face.
    const Vector3d p =
        0.04 * Vector3d(std::round(coordinate(rng) * 12), std::round(coordinate(rng) * 12),
                        std::round(coordinate(rng) * 3));
    if (p.norm() < 1e-9) {
      continue;
    }
    objects.push_back({"cube-" + std::to_string(i), cube, make_pose_rpy(p, 0, 0, 0)});
  }
  for (const Vector3d& d : {Vector3d(0.04, 0, 0), Vector3d(0, -0.04, 0), Vector3d(0, 0, 0.04)}) {
    objects.push_back({"neighbour", cube, make_pose_rpy(d, 0, 0, 0)});
    objects.back().instance_id += std::to_string(objects.size());
  }
  const Environment environment(objects);
  for (int trial = 0; trial < 20; ++trial) {
    const Pose X_WO = make_pose_rpy(
        0.04 * Vector3d(std::round(coordinate(rng) * 12), std::round(coordinate(rng) * 12), 0), 0,
        0, 0);
    const auto fast = find_contacts(*cube, X_WO, environment);
    const auto slow = find_contacts_brute_force(*cube, X_WO, environment);
    ASSERT_EQ(fast.size(), slow.size());
    for (std::size_t i = 0; i < fast.size(); ++i) {
      EXPECT_EQ(fast[i].environment_instance_id, slow[i].environment_instance_id);
      EXPECT_EQ(fast[i].manipulated_face, slow[i].manipulated_face);
      EXPECT_EQ(fast[i].environment_face, slow[i].environment_face);
    }
  }
  EXPECT_EQ(find_contacts(*cube, Pose::Identity(), environment).size(),
            find_contacts_brute_force(*cube, Pose::Identity(), environment).size());
  EXPECT_GE(find_contacts(*cube, Pose::Identity(), environment).size(), 3u);
}

TEST(relation_contacts, QueryReturnsTheBoxesThatIntersect) {
  const auto cube = shapes().find("cube");
  std::vector<EnvironmentObject> objects;
  objects.reserve(50);
  for (int i = 0; i < 50; ++i) {
    objects.push_back({"c" + std::to_string(i), cube, make_pose_rpy({0.1 * i, 0, 0}, 0, 0, 0)});
  }
  const Environment environment(objects);
  std::vector<int> found;
  environment.query(Eigen::AlignedBox3d(Vector3d(0.25, -1, -1), Vector3d(0.52, 1, 1)), found);
  EXPECT_EQ(found, (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(environment.find("c7"), 7);
  EXPECT_EQ(environment.find("nope"), -1);
}

TEST(relation_contacts, PenetrationIsFoundAndNamed) {
  const auto penetration = [](const WorldModel& w) {
    const Scene scene = make_scene(w, *w.manipulated_instance_id, shapes());
    return find_penetration(*scene.shape, scene.X_WO, scene.environment, 1e-3);
  };
  EXPECT_FALSE(penetration(castle_on_table()));
  EXPECT_FALSE(penetration(stick_into_block()));
  EXPECT_FALSE(penetration(block_in_three_wall_corner()));
  const auto sunk =
      penetration(world({table(), object("block-1", "block", at(0, 0, 0.017))}, "block-1"));
  ASSERT_TRUE(sunk);
  EXPECT_NE(sunk->find("work-table"), std::string::npos) << *sunk;
  EXPECT_NE(sunk->find("3 mm"), std::string::npos) << *sunk;
  // The table's corner inside a castle that overhangs the table's edge by 2 cm and sits 5 mm low.
  const auto corner = penetration(
      world({table(), object("castle-1", "castle", at(0.43, 0.31, 0.035))}, "castle-1"));
  ASSERT_TRUE(corner);
}

}  // namespace
}  // namespace apo::relation_classifier
