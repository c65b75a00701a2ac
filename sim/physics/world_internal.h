// sim/physics/world_internal.h — PhysicsWorld's private state (the pimpl), shared by
// physics_world.cc (building, stepping, queries) and snapshot.cc (capture, hash, the byte
// format). It includes Bullet, so nothing outside this folder's .cc files may include it.
#pragma once

#include <btBulletDynamicsCommon.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "sim/physics/physics_world.h"

namespace hrc::sim {

// The dynamic state of one body: everything Rebuild needs besides its spec.
struct BodyState {
  btTransform world = btTransform::getIdentity();
  btTransform interp = btTransform::getIdentity();  // the pose at the last step (a kinematic
                                                    // body's velocity is world - interp)
  btVector3 lin{0, 0, 0}, ang{0, 0, 0};
  btVector3 interp_lin{0, 0, 0}, interp_ang{0, 0, 0};
  int32_t activation = ACTIVE_TAG;
  btScalar deactivation_time = 0;
  uint32_t rest_steps = 0;  // consecutive steps below the rest speeds
  int32_t holder = -1;      // body id of its holder while held
  btTransform part_in_holder = btTransform::getIdentity();
  int32_t release_from = -1;  // former holder it ignores until their boxes separate
};

struct WorldState {
  int64_t steps = 0;
  bool has_last_time = false;
  int64_t last_time_ns = 0;
  std::vector<BodyState> bodies;  // by body id
};

// Bullet's dispatcher, but a pair of static or kinematic bodies is never collided (Bullet's
// own check prints a warning for it, and a held part is kinematic beside the static table).
class CellDispatcher : public btCollisionDispatcher {
 public:
  explicit CellDispatcher(btCollisionConfiguration* c) : btCollisionDispatcher(c) {}
  bool needsCollision(const btCollisionObject* a, const btCollisionObject* b) override {
    if (a->isStaticOrKinematicObject() && b->isStaticOrKinematicObject()) return false;
    return btCollisionDispatcher::needsCollision(a, b);
  }
};

// Bullet's world, but a kinematic body's velocity over a step (from its pose at the last step
// to its pose now) is worked out in double precision by the owner (Impl::SaveKinematic):
// Bullet's own, in float from a quaternion's acos, is 0.6 % off at 1 rad/s and 240 Hz and
// worse at 1 kHz.
class CellWorld : public btDiscreteDynamicsWorld {
 public:
  CellWorld(btDispatcher* d, btBroadphaseInterface* b, btConstraintSolver* s,
            btCollisionConfiguration* c, PhysicsWorld::Impl* owner)
      : btDiscreteDynamicsWorld(d, b, s, c), owner_(owner) {}
  void saveKinematicState(btScalar dt) override;

 private:
  PhysicsWorld::Impl* owner_;  // owns this world
};

struct Body {
  BodySpec spec;
  std::unique_ptr<btCollisionShape> shape;  // stateless: kept across rebuilds
  btScalar mass = 0;                        // 0 for static and kinematic bodies
  btVector3 inertia{0, 0, 0};
  std::unique_ptr<btRigidBody> rb;          // owned; in `world` while the world is built
  // Ours, not Bullet's:
  uint32_t rest_steps = 0;
  int32_t holder = -1;
  btTransform part_in_holder = btTransform::getIdentity();
  int32_t release_from = -1;

  bool IsPart() const { return !spec.kinematic && spec.mass_kg > 0; }  // can be dynamic
};

struct PhysicsWorld::Impl {
  PhysicsConfig config;
  btScalar dt = 0;
  uint32_t rest_needed = 1;  // steps below the rest speeds that make a body resting
  bool sleeping = true;

  std::vector<Body> bodies;     // by id
  std::vector<uint32_t> order;  // ids in name order: Bullet's insertion order
  std::vector<uint32_t> rank;   // rank[id]: its place in `order`
  int64_t steps = 0;
  bool has_last_time = false;
  int64_t last_time_ns = 0;
  std::vector<uint32_t> held_order;  // FollowHolders' scratch

  // Declared in construction order; destroyed in reverse (TearDown does it explicitly).
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<CellDispatcher> dispatcher;
  std::unique_ptr<btAxisSweep3> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<CellWorld> world;

  explicit Impl(const PhysicsConfig& c);
  ~Impl();
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  Impl(Impl&&) = delete;
  Impl& operator=(Impl&&) = delete;

  // physics_world.cc
  void TearDown();
  void Rebuild(const WorldState& s);  // fresh Bullet objects, bodies inserted in name order
  void StepOnce();
  void SaveKinematic();  // CellWorld::saveKinematicState
  void FollowHolders();
  void SetHeld(Body& b, bool held);  // switches a part between dynamic and kinematic
  void ApplyIgnore(uint32_t a, uint32_t b, bool ignore);
  Body& At(BodyId id);
  const Body& At(BodyId id) const;

  // snapshot.cc
  WorldState Capture() const;
  uint64_t Hash() const;
  uint64_t Fingerprint() const;
  std::vector<uint8_t> Encode(const WorldState& s) const;
  Result<WorldState> Decode(const std::vector<uint8_t>& bytes) const;
};

btTransform ToBt(const Pose& p);
Pose FromBt(const btTransform& t);
inline btVector3 ToBt(const Eigen::Vector3d& v) {
  return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z()));
}
inline Eigen::Vector3d FromBt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace hrc::sim
