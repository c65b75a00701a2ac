// sim/physics/physics_world.cc — PhysicsWorld: building the Bullet world in name order,
// stepping it in whole fixed steps, kinematic bodies, holds, and the queries. The state's
// capture, hash and byte format are in snapshot.cc. Design: sim/physics/README.md.
#include <BulletCollision/BroadphaseCollision/btAxisSweep3.h>
#include <LinearMath/btAabbUtil2.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "sim/physics/world_internal.h"

namespace hrc::sim {

namespace {

bool Finite(double x) { return std::isfinite(x); }

// floor(a * b / c) for a >= 0 and 0 < b, c <= 1e9 without overflow: (a % c) * b < 1e18.
int64_t MulDiv(int64_t a, int64_t b, int64_t c) { return (a / c) * b + (a % c) * b / c; }

Status CheckPose(const Pose& p, const std::string& what) {
  const Eigen::Matrix3d r = p.linear();
  for (int i = 0; i < 3; ++i) {
    if (!Finite(p.translation()[i])) return InvalidArgument(what + ": translation is not finite");
    for (int j = 0; j < 3; ++j) {
      if (!Finite(r(i, j))) return InvalidArgument(what + ": rotation is not finite");
    }
  }
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      r.determinant() < 0) {
    return InvalidArgument(what + ": rotation is not a proper orthonormal matrix");
  }
  return {};
}

Status CheckSpec(const BodySpec& s) {
  const std::string at = "AddBody '" + s.name + "'";
  if (s.name.empty()) return InvalidArgument("AddBody: name is empty");
  const Shape& sh = s.shape;
  switch (sh.kind) {
    case Shape::Kind::kBox:
      for (int i = 0; i < 3; ++i) {
        if (!(sh.half_extents[i] > 0) || !Finite(sh.half_extents[i])) {
          return InvalidArgument(at + ": shape.half_extents must be > 0");
        }
      }
      break;
    case Shape::Kind::kCylinder:
    case Shape::Kind::kCapsule:
      if (!(sh.radius > 0) || !Finite(sh.radius)) {
        return InvalidArgument(at + ": shape.radius must be > 0");
      }
      if (!(sh.half_length > 0) || !Finite(sh.half_length)) {
        return InvalidArgument(at + ": shape.half_length must be > 0");
      }
      break;
  }
  if (!(s.mass_kg >= 0) || !Finite(s.mass_kg)) {
    return InvalidArgument(at + ": mass_kg must be >= 0");
  }
  if (!(s.friction >= 0) || !Finite(s.friction)) {
    return InvalidArgument(at + ": friction must be >= 0");
  }
  if (!(s.rolling_friction >= 0) || !Finite(s.rolling_friction)) {
    return InvalidArgument(at + ": rolling_friction must be >= 0");
  }
  if (!(s.restitution >= 0 && s.restitution <= 1)) {
    return InvalidArgument(at + ": restitution: 0..1");
  }
  if (!(s.linear_damping >= 0 && s.linear_damping <= 1)) {
    return InvalidArgument(at + ": linear_damping: 0..1");
  }
  if (!(s.angular_damping >= 0 && s.angular_damping <= 1)) {
    return InvalidArgument(at + ": angular_damping: 0..1");
  }
  return CheckPose(s.pose, at + ": pose");
}

std::unique_ptr<btCollisionShape> MakeShape(const Shape& s, double config_margin) {
  switch (s.kind) {
    case Shape::Kind::kBox: {
      auto b = std::make_unique<btBoxShape>(ToBt(s.half_extents));
      b->setMargin(btScalar(std::min(config_margin, 0.25 * s.half_extents.minCoeff())));
      return b;
    }
    case Shape::Kind::kCylinder: {
      auto c = std::make_unique<btCylinderShapeZ>(
          btVector3(btScalar(s.radius), btScalar(s.radius), btScalar(s.half_length)));
      c->setMargin(btScalar(std::min(config_margin, 0.25 * std::min(s.radius, s.half_length))));
      return c;
    }
    case Shape::Kind::kCapsule:  // its margin is its radius
      return std::make_unique<btCapsuleShapeZ>(btScalar(s.radius), btScalar(2 * s.half_length));
  }
  std::abort();
}

}  // namespace

// ---- Public small types ---------------------------------------------------------------------

Shape Shape::Box(const Eigen::Vector3d& half_extents) {
  Shape s;
  s.kind = Kind::kBox;
  s.half_extents = half_extents;
  return s;
}
Shape Shape::Cylinder(double radius, double half_height) {
  Shape s;
  s.kind = Kind::kCylinder;
  s.radius = radius;
  s.half_length = half_height;
  return s;
}
Shape Shape::Capsule(double radius, double half_length) {
  Shape s;
  s.kind = Kind::kCapsule;
  s.radius = radius;
  s.half_length = half_length;
  return s;
}

btTransform ToBt(const Pose& p) {
  const Eigen::Matrix3d& r = p.linear();
  btMatrix3x3 m(btScalar(r(0, 0)), btScalar(r(0, 1)), btScalar(r(0, 2)), btScalar(r(1, 0)),
                btScalar(r(1, 1)), btScalar(r(1, 2)), btScalar(r(2, 0)), btScalar(r(2, 1)),
                btScalar(r(2, 2)));
  return btTransform(m, ToBt(Eigen::Vector3d(p.translation())));
}

Pose FromBt(const btTransform& t) {
  Pose p = Pose::Identity();
  const btMatrix3x3& m = t.getBasis();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) p.linear()(i, j) = m[i][j];
  }
  p.translation() = FromBt(t.getOrigin());
  return p;
}

// ---- Impl: building -------------------------------------------------------------------------

PhysicsWorld::Impl::Impl(const PhysicsConfig& c) : config(c) {
  dt = btScalar(1.0 / c.rate_hz);
  const int64_t need = MulDiv(c.rest_time_ns, c.rate_hz, 1'000'000'000) +
                       ((c.rest_time_ns % 1'000'000'000) * c.rate_hz % 1'000'000'000 != 0);
  // ceil(rest_time / step)
  rest_needed = static_cast<uint32_t>(std::max<int64_t>(1, need));
  sleeping = c.sleep_linear_mps > 0 || c.sleep_angular_rps > 0;
  Rebuild(WorldState{});
}

PhysicsWorld::Impl::~Impl() { TearDown(); }

void PhysicsWorld::Impl::TearDown() {
  // The world reads its objects, broadphase and dispatcher while it is destroyed.
  world.reset();
  for (Body& b : bodies) b.rb.reset();
  solver.reset();
  broadphase.reset();
  dispatcher.reset();
  collision_config.reset();
}

void PhysicsWorld::Impl::Rebuild(const WorldState& s) {
  TearDown();
  steps = s.steps;
  has_last_time = s.has_last_time;
  last_time_ns = s.last_time_ns;

  collision_config = std::make_unique<btDefaultCollisionConfiguration>();
  // A full contact manifold in one step (not one point per step): a leg standing on its end
  // is held by several points at once, also in the first step after a rebuild.
  collision_config->setConvexConvexMultipointIterations(3, 3);
  collision_config->setPlaneConvexMultipointIterations(3, 3);
  dispatcher = std::make_unique<CellDispatcher>(collision_config.get());
  // Sweep and prune: no comparison of heap addresses (Bullet's dynamic AABB tree rotates
  // its nodes by address), and no ray accelerator (the same tree) either.
  const btScalar e = btScalar(config.half_extent_m);
  const auto handles = static_cast<unsigned short>(std::min<size_t>(bodies.size() + 8, 65000));
  broadphase = std::make_unique<btAxisSweep3>(btVector3(-e, -e, -e), btVector3(e, e, e), handles,
                                              nullptr, /*disableRaycastAccelerator=*/true);
  solver = std::make_unique<btSequentialImpulseConstraintSolver>();
  world = std::make_unique<CellWorld>(dispatcher.get(), broadphase.get(), solver.get(),
                                      collision_config.get(), this);
  world->setGravity(ToBt(config.gravity));
  world->setForceUpdateAllAabbs(false);
  // Pairs and manifolds in the order of the bodies' broadphase ids, whatever the pair cache's
  // history.
  world->getDispatchInfo().m_deterministicOverlappingPairs = true;
  btContactSolverInfo& info = world->getSolverInfo();
  info.m_numIterations = config.solver_iterations;
  if (!config.warm_starting) info.m_solverMode &= ~SOLVER_USE_WARMSTARTING;

  for (uint32_t id : order) {
    Body& b = bodies[id];
    const BodyState& st = s.bodies[id];
    b.rest_steps = st.rest_steps;
    b.holder = st.holder;
    b.part_in_holder = st.part_in_holder;
    b.release_from = st.release_from;
    const bool held = b.holder >= 0;
    const bool dynamic = b.IsPart() && !held;
    btRigidBody::btRigidBodyConstructionInfo ci(dynamic ? b.mass : 0, nullptr, b.shape.get(),
                                                dynamic ? b.inertia : btVector3(0, 0, 0));
    ci.m_startWorldTransform = st.world;
    ci.m_friction = btScalar(b.spec.friction);
    ci.m_rollingFriction = btScalar(b.spec.rolling_friction);
    ci.m_restitution = btScalar(b.spec.restitution);
    ci.m_linearDamping = btScalar(b.spec.linear_damping);
    ci.m_angularDamping = btScalar(b.spec.angular_damping);
    ci.m_linearSleepingThreshold = btScalar(config.sleep_linear_mps);
    ci.m_angularSleepingThreshold = btScalar(config.sleep_angular_rps);
    b.rb = std::make_unique<btRigidBody>(ci);
    btRigidBody* rb = b.rb.get();
    rb->setUserIndex(static_cast<int>(id));
    if (b.spec.kinematic || held) {
      rb->setCollisionFlags((rb->getCollisionFlags() & ~btCollisionObject::CF_STATIC_OBJECT) |
                            btCollisionObject::CF_KINEMATIC_OBJECT);
    }
    rb->setCenterOfMassTransform(st.world);
    rb->setInterpolationWorldTransform(st.interp);
    rb->setLinearVelocity(st.lin);
    rb->setAngularVelocity(st.ang);
    rb->setInterpolationLinearVelocity(st.interp_lin);
    rb->setInterpolationAngularVelocity(st.interp_ang);
    // Every body in one broadphase group: the dispatcher skips static/kinematic pairs, so a
    // part switching between dynamic and held needs no new filter.
    world->addRigidBody(rb, btBroadphaseProxy::DefaultFilter, btBroadphaseProxy::AllFilter);
    if (b.IsPart()) rb->setGravity(ToBt(config.gravity));  // also while held, for Detach
    if (b.spec.kinematic || held || (dynamic && !sleeping)) {
      rb->forceActivationState(DISABLE_DEACTIVATION);
    } else if (dynamic) {
      rb->forceActivationState(st.activation);
    }
    rb->setDeactivationTime(st.deactivation_time);
  }
  for (uint32_t id : order) {
    const Body& b = bodies[id];
    if (b.holder >= 0) ApplyIgnore(id, static_cast<uint32_t>(b.holder), true);
    if (b.release_from >= 0) ApplyIgnore(id, static_cast<uint32_t>(b.release_from), true);
  }
}

void PhysicsWorld::Impl::ApplyIgnore(uint32_t a, uint32_t b, bool ignore) {
  bodies[a].rb->setIgnoreCollisionCheck(bodies[b].rb.get(), ignore);
  bodies[b].rb->setIgnoreCollisionCheck(bodies[a].rb.get(), ignore);
}

void PhysicsWorld::Impl::SetHeld(Body& b, bool held) {
  btRigidBody* rb = b.rb.get();
  if (held) {
    // Drop its contact caches: a kinematic part's pairs with the static table are never
    // collided again, so their old points would linger (in Contacts, and after Detach).
    broadphase->getOverlappingPairCache()->cleanProxyFromPairs(rb->getBroadphaseHandle(),
                                                               dispatcher.get());
    rb->setMassProps(0, btVector3(0, 0, 0));
    rb->setCollisionFlags((rb->getCollisionFlags() & ~btCollisionObject::CF_STATIC_OBJECT) |
                          btCollisionObject::CF_KINEMATIC_OBJECT);
    rb->setLinearVelocity(btVector3(0, 0, 0));
    rb->setAngularVelocity(btVector3(0, 0, 0));
    rb->forceActivationState(DISABLE_DEACTIVATION);
  } else {
    rb->setMassProps(b.mass, b.inertia);
    rb->setCollisionFlags(rb->getCollisionFlags() & ~btCollisionObject::CF_KINEMATIC_OBJECT);
    rb->setGravity(ToBt(config.gravity));
    rb->forceActivationState(sleeping ? ACTIVE_TAG : DISABLE_DEACTIVATION);
    rb->setDeactivationTime(0);
  }
  rb->updateInertiaTensor();
  b.rest_steps = 0;
}

// ---- Impl: stepping -------------------------------------------------------------------------

void PhysicsWorld::Impl::FollowHolders() {
  // Holders before what they hold: by depth in the chain of holds, then by name.
  held_order.clear();
  for (uint32_t id : order) {
    if (bodies[id].holder >= 0) held_order.push_back(id);
  }
  if (held_order.empty()) return;
  auto depth = [&](uint32_t id) {
    int d = 0;
    for (int32_t h = bodies[id].holder; h >= 0; h = bodies[size_t(h)].holder) ++d;
    return d;
  };
  std::stable_sort(held_order.begin(), held_order.end(),
                   [&](uint32_t a, uint32_t b) { return depth(a) < depth(b); });
  for (uint32_t id : held_order) {
    Body& b = bodies[id];
    const btTransform want = bodies[static_cast<size_t>(b.holder)].rb->getWorldTransform() *
                             b.part_in_holder;
    if (!(want == b.rb->getWorldTransform())) {
      b.rb->setWorldTransform(want);  // the interpolation pose stays: Bullet derives velocity
      world->updateSingleAabb(b.rb.get());
    }
  }
}

void CellWorld::saveKinematicState(btScalar) { owner_->SaveKinematic(); }

void PhysicsWorld::Impl::SaveKinematic() {
  const double inv_dt = config.rate_hz;
  for (uint32_t id : order) {
    btRigidBody* rb = bodies[id].rb.get();
    if (!rb->isKinematicObject()) continue;
    const Pose from = FromBt(rb->getInterpolationWorldTransform());
    const Pose to = FromBt(rb->getWorldTransform());
    const Eigen::Vector3d lin = (to.translation() - from.translation()) * inv_dt;
    const Eigen::AngleAxisd turn(Eigen::Matrix3d(to.linear() * from.linear().transpose()));
    const Eigen::Vector3d ang = turn.axis() * (turn.angle() * inv_dt);
    rb->setLinearVelocity(ToBt(lin));
    rb->setAngularVelocity(ToBt(ang));
    rb->setInterpolationLinearVelocity(rb->getLinearVelocity());
    rb->setInterpolationAngularVelocity(rb->getAngularVelocity());
    rb->setInterpolationWorldTransform(rb->getWorldTransform());
  }
}

void PhysicsWorld::Impl::StepOnce() {
  // maxSubSteps 0: exactly one step of dt, no accumulator. Kinematic bodies get the velocity
  // from their pose at the last step to their pose now (SaveKinematic).
  world->stepSimulation(dt, 0, dt);
  ++steps;
  FollowHolders();  // a dynamic holder moved during the step
  const btScalar lin2 = btScalar(config.rest_linear_mps * config.rest_linear_mps);
  const btScalar ang2 = btScalar(config.rest_angular_rps * config.rest_angular_rps);
  for (uint32_t id : order) {
    Body& b = bodies[id];
    btRigidBody* rb = b.rb.get();
    if (b.IsPart() && b.holder < 0) {
      const bool slow = rb->getLinearVelocity().length2() < lin2 &&
                        rb->getAngularVelocity().length2() < ang2;
      b.rest_steps = slow ? std::min(b.rest_steps + 1, rest_needed) : 0;
    }
    if (b.release_from >= 0) {
      btVector3 a0, a1, h0, h1;
      rb->getAabb(a0, a1);
      bodies[static_cast<size_t>(b.release_from)].rb->getAabb(h0, h1);
      if (!TestAabbAgainstAabb2(a0, a1, h0, h1)) {
        ApplyIgnore(id, static_cast<uint32_t>(b.release_from), false);
        b.release_from = -1;
      }
    }
  }
}

Body& PhysicsWorld::Impl::At(BodyId id) {
  const auto i = static_cast<size_t>(id);
  if (i >= bodies.size()) {
    std::fprintf(stderr, "PhysicsWorld: unknown body id %zu (%zu bodies)\n", i, bodies.size());
    std::abort();  // ids come from AddBody: a developer's mistake
  }
  return bodies[i];
}
const Body& PhysicsWorld::Impl::At(BodyId id) const {
  return const_cast<Impl*>(this)->At(id);
}

// ---- PhysicsWorld ---------------------------------------------------------------------------

Status PhysicsWorld::ValidateConfig(const PhysicsConfig& c) {
  if (c.rate_hz < 1 || c.rate_hz > 100000) return InvalidArgument("physics: rate_hz: 1..100000");
  for (int i = 0; i < 3; ++i) {
    if (!Finite(c.gravity[i])) return InvalidArgument("physics: gravity is not finite");
  }
  if (!(c.half_extent_m > 0) || !Finite(c.half_extent_m)) {
    return InvalidArgument("physics: half_extent_m must be > 0");
  }
  if (c.solver_iterations < 1 || c.solver_iterations > 1000) {
    return InvalidArgument("physics: solver_iterations: 1..1000");
  }
  if (!(c.collision_margin_m > 0) || !Finite(c.collision_margin_m)) {
    return InvalidArgument("physics: collision_margin_m must be > 0");
  }
  if (!(c.sleep_linear_mps >= 0) || !(c.sleep_angular_rps >= 0)) {
    return InvalidArgument("physics: sleep speeds must be >= 0");
  }
  if (!(c.rest_linear_mps > 0) || !(c.rest_angular_rps > 0)) {
    return InvalidArgument("physics: rest speeds must be > 0");
  }
  if (c.rest_time_ns < 0) return InvalidArgument("physics: rest_time_ns must be >= 0");
  if (!(c.contact_distance_m >= 0) || !Finite(c.contact_distance_m)) {
    return InvalidArgument("physics: contact_distance_m must be >= 0");
  }
  return {};
}

PhysicsWorld::PhysicsWorld(const PhysicsConfig& config) {
  const Status st = ValidateConfig(config);
  if (!st.ok()) {
    std::fprintf(stderr, "PhysicsWorld: %s\n", st.ToString().c_str());
    std::abort();
  }
  impl_ = std::make_unique<Impl>(config);
}

PhysicsWorld::~PhysicsWorld() = default;
PhysicsWorld::PhysicsWorld(PhysicsWorld&&) noexcept = default;
PhysicsWorld& PhysicsWorld::operator=(PhysicsWorld&&) noexcept = default;

Result<BodyId> PhysicsWorld::AddBody(const BodySpec& spec) {
  Impl& w = *impl_;
  if (Status st = CheckSpec(spec); !st.ok()) return st;
  if (Find(spec.name)) return InvalidArgument("AddBody '" + spec.name + "': name is taken");
  WorldState s = w.Capture();

  Body b;
  b.spec = spec;
  b.shape = MakeShape(spec.shape, w.config.collision_margin_m);
  if (b.IsPart()) {
    b.mass = btScalar(spec.mass_kg);
    b.shape->calculateLocalInertia(b.mass, b.inertia);
  }
  const auto id = static_cast<uint32_t>(w.bodies.size());
  w.bodies.push_back(std::move(b));
  BodyState bs;
  bs.world = bs.interp = ToBt(spec.pose);
  s.bodies.push_back(bs);

  auto at = std::lower_bound(w.order.begin(), w.order.end(), spec.name,
                             [&](uint32_t i, const std::string& n) { return w.bodies[i].spec.name < n; });
  w.order.insert(at, id);
  w.rank.assign(w.bodies.size(), 0);
  for (uint32_t r = 0; r < w.order.size(); ++r) w.rank[w.order[r]] = r;
  w.Rebuild(s);
  return BodyId{id};
}

Status PhysicsWorld::SetKinematicPose(BodyId id, const Pose& pose) {
  Impl& w = *impl_;
  Body& b = w.At(id);
  if (!b.spec.kinematic) {
    return InvalidArgument("SetKinematicPose '" + b.spec.name + "': not a kinematic body");
  }
  if (Status st = CheckPose(pose, "SetKinematicPose '" + b.spec.name + "'"); !st.ok()) {
    return st;
  }
  b.rb->setWorldTransform(ToBt(pose));
  w.world->updateSingleAabb(b.rb.get());
  w.FollowHolders();
  return {};
}

Status PhysicsWorld::Attach(BodyId part, BodyId holder, const Pose& part_in_holder) {
  Impl& w = *impl_;
  Body& p = w.At(part);
  Body& h = w.At(holder);
  const std::string at = "Attach '" + p.spec.name + "' to '" + h.spec.name + "'";
  if (part == holder) return InvalidArgument(at + ": a body cannot hold itself");
  if (Status st = CheckPose(part_in_holder, at); !st.ok()) return st;
  if (!p.IsPart()) return FailedPrecondition(at + ": the part is static or kinematic");
  if (p.holder >= 0) return FailedPrecondition(at + ": the part is already held");
  for (int32_t c = h.holder; c >= 0; c = w.bodies[size_t(c)].holder) {
    if (c == static_cast<int32_t>(part)) {
      return FailedPrecondition(at + ": the holder is held by the part");
    }
  }
  const auto pi = static_cast<uint32_t>(part), hi = static_cast<uint32_t>(holder);
  if (p.release_from >= 0) {
    w.ApplyIgnore(pi, static_cast<uint32_t>(p.release_from), false);
    p.release_from = -1;
  }
  w.SetHeld(p, true);
  p.holder = static_cast<int32_t>(hi);
  p.part_in_holder = ToBt(part_in_holder);
  w.ApplyIgnore(pi, hi, true);
  // At its place in the holder at once, without velocity (its pose at the last step is set
  // there too).
  const btTransform there = h.rb->getWorldTransform() * p.part_in_holder;
  p.rb->setCenterOfMassTransform(there);
  p.rb->setInterpolationWorldTransform(there);
  w.world->updateSingleAabb(p.rb.get());
  w.FollowHolders();  // what the part holds comes along
  return {};
}

Status PhysicsWorld::AttachAsIs(BodyId part, BodyId holder) {
  const Impl& w = *impl_;
  const btTransform rel =
      w.At(holder).rb->getWorldTransform().inverseTimes(w.At(part).rb->getWorldTransform());
  return Attach(part, holder, FromBt(rel));
}

Status PhysicsWorld::Detach(BodyId part) {
  Impl& w = *impl_;
  Body& p = w.At(part);
  if (p.holder < 0) return FailedPrecondition("Detach '" + p.spec.name + "': it is not held");
  const auto hi = static_cast<uint32_t>(p.holder);
  const btRigidBody* h = w.bodies[hi].rb.get();
  const btVector3 r = p.rb->getWorldTransform().getOrigin() - h->getWorldTransform().getOrigin();
  const btVector3 v = h->getLinearVelocity() + h->getAngularVelocity().cross(r);
  const btVector3 om = h->getAngularVelocity();
  p.holder = -1;
  w.SetHeld(p, false);
  p.rb->setLinearVelocity(v);
  p.rb->setAngularVelocity(om);
  p.release_from = static_cast<int32_t>(hi);  // still ignoring it (ApplyIgnore at Attach)
  return {};
}

std::optional<BodyId> PhysicsWorld::HolderOf(BodyId part) const {
  const Body& p = impl_->At(part);
  if (p.holder < 0) return std::nullopt;
  return BodyId{static_cast<uint32_t>(p.holder)};
}

void PhysicsWorld::Step(int64_t n) {
  for (int64_t i = 0; i < n; ++i) impl_->StepOnce();
}

Result<int64_t> PhysicsWorld::AdvanceTo(int64_t t) {
  Impl& w = *impl_;
  if (t < 0) return InvalidArgument("AdvanceTo: negative time " + std::to_string(t));
  if (w.has_last_time && t < w.last_time_ns) {
    return InvalidArgument("AdvanceTo: " + std::to_string(t) + " ns is before the last call's " +
                   std::to_string(w.last_time_ns) + " ns");
  }
  w.has_last_time = true;
  w.last_time_ns = t;
  const int64_t target = MulDiv(t, w.config.rate_hz, 1'000'000'000);  // floor(t / step)
  const int64_t n = std::max<int64_t>(0, target - w.steps);
  Step(n);
  return n;
}

int64_t PhysicsWorld::StepCount() const { return impl_->steps; }
int64_t PhysicsWorld::StepNs(int64_t step) const {
  return MulDiv(step, 1'000'000'000, impl_->config.rate_hz);
}
double PhysicsWorld::StepSeconds() const { return 1.0 / impl_->config.rate_hz; }

size_t PhysicsWorld::BodyCount() const { return impl_->bodies.size(); }
const BodySpec& PhysicsWorld::Spec(BodyId id) const { return impl_->At(id).spec; }

std::optional<BodyId> PhysicsWorld::Find(const std::string& name) const {
  const Impl& w = *impl_;
  auto at = std::lower_bound(w.order.begin(), w.order.end(), name,
                             [&](uint32_t i, const std::string& n) { return w.bodies[i].spec.name < n; });
  if (at == w.order.end() || w.bodies[*at].spec.name != name) return std::nullopt;
  return BodyId{*at};
}

Pose PhysicsWorld::PoseOf(BodyId id) const { return FromBt(impl_->At(id).rb->getWorldTransform()); }

Velocity PhysicsWorld::VelocityOf(BodyId id) const {
  const btRigidBody* rb = impl_->At(id).rb.get();
  return {FromBt(rb->getLinearVelocity()), FromBt(rb->getAngularVelocity())};
}

bool PhysicsWorld::IsResting(BodyId id) const {
  const Impl& w = *impl_;
  const Body& b = w.At(id);
  const btRigidBody* rb = b.rb.get();
  if (!b.spec.kinematic && !b.IsPart()) return true;  // static
  if (b.spec.kinematic || b.holder >= 0) {
    return rb->getLinearVelocity().isZero() && rb->getAngularVelocity().isZero();
  }
  return rb->getActivationState() == ISLAND_SLEEPING || b.rest_steps >= w.rest_needed;
}

std::vector<Contact> PhysicsWorld::Contacts(BodyId id) const {
  const Impl& w = *impl_;
  const btRigidBody* me = w.At(id).rb.get();
  const btScalar limit = btScalar(w.config.contact_distance_m);
  std::vector<Contact> out;
  btDispatcher* d = w.world->getDispatcher();
  for (int m = 0; m < d->getNumManifolds(); ++m) {
    const btPersistentManifold* pm = d->getManifoldByIndexInternal(m);
    const bool first = pm->getBody0() == me;
    if (!first && pm->getBody1() != me) continue;
    const btCollisionObject* other = first ? pm->getBody1() : pm->getBody0();
    if (me->isStaticOrKinematicObject() && other->isStaticOrKinematicObject()) continue;
    for (int k = 0; k < pm->getNumContacts(); ++k) {
      const btManifoldPoint& pt = pm->getContactPoint(k);
      if (!(pt.getDistance() < limit)) continue;
      Contact c;
      c.other = BodyId{static_cast<uint32_t>(other->getUserIndex())};
      c.point = FromBt(first ? pt.getPositionWorldOnA() : pt.getPositionWorldOnB());
      c.normal = FromBt(first ? pt.m_normalWorldOnB : -pt.m_normalWorldOnB);
      c.distance_m = pt.getDistance();
      auto same = std::find_if(out.begin(), out.end(), [&](const Contact& o) { return o.other == c.other; });
      if (same == out.end()) {
        out.push_back(c);
      } else if (c.distance_m < same->distance_m) {
        *same = c;
      }
    }
  }
  std::sort(out.begin(), out.end(), [&](const Contact& a, const Contact& b) {
    return w.rank[static_cast<size_t>(a.other)] < w.rank[static_cast<size_t>(b.other)];
  });
  return out;
}

bool PhysicsWorld::Touching(BodyId a, BodyId b) const {
  for (const Contact& c : Contacts(a)) {
    if (c.other == b) return true;
  }
  return false;
}

namespace {
struct ClosestIgnoring : btCollisionWorld::ClosestRayResultCallback {
  ClosestIgnoring(const btVector3& a, const btVector3& b, const btCollisionObject* ignore)
      : ClosestRayResultCallback(a, b), ignore_(ignore) {}
  bool needsCollision(btBroadphaseProxy* proxy) const override {
    if (ignore_ && proxy->m_clientObject == ignore_) return false;
    return ClosestRayResultCallback::needsCollision(proxy);
  }
  const btCollisionObject* ignore_;
};
}  // namespace

std::optional<RayHit> PhysicsWorld::RayCast(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                            std::optional<BodyId> ignore) const {
  const Impl& w = *impl_;
  const btCollisionObject* skip = ignore ? w.At(*ignore).rb.get() : nullptr;
  ClosestIgnoring cb(ToBt(from), ToBt(to), skip);
  w.world->rayTest(ToBt(from), ToBt(to), cb);
  if (!cb.hasHit()) return std::nullopt;
  RayHit h;
  h.body = BodyId{static_cast<uint32_t>(cb.m_collisionObject->getUserIndex())};
  h.point = FromBt(cb.m_hitPointWorld);
  h.normal = FromBt(cb.m_hitNormalWorld);
  h.fraction = cb.m_closestHitFraction;
  return h;
}

uint64_t PhysicsWorld::StateHash() const { return impl_->Hash(); }
uint64_t PhysicsWorld::SceneFingerprint() const { return impl_->Fingerprint(); }

std::vector<uint8_t> PhysicsWorld::Snapshot() {
  Impl& w = *impl_;
  std::vector<uint8_t> bytes = w.Encode(w.Capture());
  Result<WorldState> back = w.Decode(bytes);
  if (!back.ok()) {
    std::fprintf(stderr, "PhysicsWorld::Snapshot: %s\n", back.status().ToString().c_str());
    std::abort();  // our own encoding does not read back: a bug
  }
  w.Rebuild(*back);
  return bytes;
}

Status PhysicsWorld::Restore(const std::vector<uint8_t>& bytes) {
  Impl& w = *impl_;
  Result<WorldState> s = w.Decode(bytes);
  if (!s.ok()) return s.status();
  w.Rebuild(*s);
  return {};
}

}  // namespace hrc::sim
