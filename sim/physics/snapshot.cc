// sim/physics/snapshot.cc — the world's dynamic state: its capture from Bullet, the state
// hash, the scene fingerprint and the snapshot's byte format (sim/physics/README.md,
// "Snapshot format"). Every multi-byte field is little-endian; floats are their IEEE-754 bits.
#include <cstring>

#include "sim/draw/draw.h"
#include "sim/physics/world_internal.h"

namespace hrc::sim {

namespace {

constexpr char kMagic[8] = {'H', 'R', 'C', 'P', 'H', 'Y', 'S', '\0'};
constexpr uint32_t kVersion = 1;
constexpr uint64_t kFnvOffset = kFnv1aOffset;

void Fnv(uint64_t& h, const void* p, size_t n) { h = Fnv1aAppend(h, p, n); }
template <class T>
void FnvOf(uint64_t& h, T v) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  Fnv(h, b, sizeof(T));  // x86-64 and every target we build for: little-endian
}
void FnvVec(uint64_t& h, const btVector3& v) {
  FnvOf(h, v.x());
  FnvOf(h, v.y());
  FnvOf(h, v.z());  // not the fourth float: Bullet leaves it unset
}
void FnvTransform(uint64_t& h, const btTransform& t) {
  for (int i = 0; i < 3; ++i) FnvVec(h, t.getBasis()[i]);
  FnvVec(h, t.getOrigin());
}

class Writer {
 public:
  void U32(uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
  }
  void U64(uint64_t v) {
    for (int i = 0; i < 8; ++i) out.push_back(uint8_t(v >> (8 * i)));
  }
  void I32(int32_t v) { U32(static_cast<uint32_t>(v)); }
  void F32(btScalar f) {
    static_assert(sizeof(btScalar) == 4, "Bullet in single precision (README)");
    uint32_t u;
    std::memcpy(&u, &f, 4);
    U32(u);
  }
  void Vec(const btVector3& v) {
    F32(v.x());
    F32(v.y());
    F32(v.z());
  }
  void Transform(const btTransform& t) {
    for (int i = 0; i < 3; ++i) Vec(t.getBasis()[i]);
    Vec(t.getOrigin());
  }
  std::vector<uint8_t> out;
};

class Reader {
 public:
  Reader(const uint8_t* p, size_t n) : p_(p), n_(n) {}
  bool U32(uint32_t& v) {
    if (n_ - at_ < 4) return false;
    v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(p_[at_ + i]) << (8 * i);
    at_ += 4;
    return true;
  }
  bool U64(uint64_t& v) {
    if (n_ - at_ < 8) return false;
    v = 0;
    for (int i = 0; i < 8; ++i) v |= uint64_t(p_[at_ + i]) << (8 * i);
    at_ += 8;
    return true;
  }
  bool I32(int32_t& v) {
    uint32_t u;
    if (!U32(u)) return false;
    v = static_cast<int32_t>(u);
    return true;
  }
  bool F32(btScalar& f) {
    uint32_t u;
    if (!U32(u)) return false;
    std::memcpy(&f, &u, 4);
    return true;
  }
  bool Vec(btVector3& v) {
    btScalar x, y, z;
    if (!F32(x) || !F32(y) || !F32(z)) return false;
    v.setValue(x, y, z);
    return true;
  }
  bool Transform(btTransform& t) {
    btVector3 r0, r1, r2, o;
    if (!Vec(r0) || !Vec(r1) || !Vec(r2) || !Vec(o)) return false;
    t.getBasis().setValue(r0.x(), r0.y(), r0.z(), r1.x(), r1.y(), r1.z(), r2.x(), r2.y(), r2.z());
    t.setOrigin(o);
    return true;
  }
  size_t at() const { return at_; }

 private:
  const uint8_t* p_;
  size_t n_;
  size_t at_ = 0;
};

Status Bad(Code c, const std::string& m) { return {c, "Restore: " + m}; }

}  // namespace

WorldState PhysicsWorld::Impl::Capture() const {
  WorldState s;
  s.steps = steps;
  s.has_last_time = has_last_time;
  s.last_time_ns = last_time_ns;
  s.bodies.resize(bodies.size());
  for (size_t i = 0; i < bodies.size(); ++i) {
    const Body& b = bodies[i];
    BodyState& st = s.bodies[i];
    st.rest_steps = b.rest_steps;
    st.holder = b.holder;
    st.part_in_holder = b.part_in_holder;
    st.release_from = b.release_from;
    const btRigidBody* rb = b.rb.get();
    if (rb == nullptr) continue;  // (never: every body is built)
    st.world = rb->getWorldTransform();
    st.interp = rb->getInterpolationWorldTransform();
    st.lin = rb->getLinearVelocity();
    st.ang = rb->getAngularVelocity();
    st.interp_lin = rb->getInterpolationLinearVelocity();
    st.interp_ang = rb->getInterpolationAngularVelocity();
    st.activation = rb->getActivationState();
    st.deactivation_time = rb->getDeactivationTime();
  }
  return s;
}

uint64_t PhysicsWorld::Impl::Hash() const {
  uint64_t h = kFnvOffset;
  for (uint32_t id : order) {
    const btRigidBody* rb = bodies[id].rb.get();
    FnvTransform(h, rb->getWorldTransform());
    FnvVec(h, rb->getLinearVelocity());
    FnvVec(h, rb->getAngularVelocity());
  }
  return h;
}

uint64_t PhysicsWorld::Impl::Fingerprint() const {
  uint64_t h = kFnvOffset;
  const PhysicsConfig& c = config;
  FnvOf(h, c.rate_hz);
  for (int i = 0; i < 3; ++i) FnvOf(h, c.gravity[i]);
  FnvOf(h, c.half_extent_m);
  FnvOf(h, c.solver_iterations);
  FnvOf(h, uint8_t(c.warm_starting));
  FnvOf(h, c.collision_margin_m);
  FnvOf(h, c.sleep_linear_mps);
  FnvOf(h, c.sleep_angular_rps);
  FnvOf(h, c.rest_linear_mps);
  FnvOf(h, c.rest_angular_rps);
  FnvOf(h, c.rest_time_ns);
  FnvOf(h, c.contact_distance_m);
  FnvOf(h, uint32_t(order.size()));
  for (uint32_t id : order) {
    const BodySpec& s = bodies[id].spec;
    Fnv(h, s.name.data(), s.name.size());
    FnvOf(h, uint8_t(0));
    FnvOf(h, static_cast<int32_t>(s.shape.kind));
    for (int i = 0; i < 3; ++i) FnvOf(h, s.shape.half_extents[i]);
    FnvOf(h, s.shape.radius);
    FnvOf(h, s.shape.half_length);
    FnvOf(h, s.mass_kg);
    FnvOf(h, uint8_t(s.kinematic));
    FnvOf(h, s.friction);
    FnvOf(h, s.rolling_friction);
    FnvOf(h, s.restitution);
    FnvOf(h, s.linear_damping);
    FnvOf(h, s.angular_damping);
  }
  return h;
}

std::vector<uint8_t> PhysicsWorld::Impl::Encode(const WorldState& s) const {
  Writer w;
  w.out.insert(w.out.end(), kMagic, kMagic + 8);
  w.U32(kVersion);
  w.U64(Fingerprint());
  w.U64(static_cast<uint64_t>(s.steps));
  w.U32(s.has_last_time ? 1 : 0);
  w.U64(static_cast<uint64_t>(s.last_time_ns));
  w.U32(static_cast<uint32_t>(order.size()));
  auto ref = [&](int32_t id) { return id < 0 ? -1 : static_cast<int32_t>(rank[size_t(id)]); };
  for (uint32_t id : order) {
    const BodyState& b = s.bodies[id];
    w.Transform(b.world);
    w.Transform(b.interp);
    w.Vec(b.lin);
    w.Vec(b.ang);
    w.Vec(b.interp_lin);
    w.Vec(b.interp_ang);
    w.I32(b.activation);
    w.F32(b.deactivation_time);
    w.U32(b.rest_steps);
    w.I32(ref(b.holder));
    w.Transform(b.part_in_holder);
    w.I32(ref(b.release_from));
  }
  uint64_t h = kFnvOffset;
  Fnv(h, w.out.data(), w.out.size());
  w.U64(h);
  return std::move(w.out);
}

Result<WorldState> PhysicsWorld::Impl::Decode(const std::vector<uint8_t>& bytes) const {
  if (bytes.size() < 8 + 4 + 8 || std::memcmp(bytes.data(), kMagic, 8) != 0) {
    return Bad(Code::kInvalidArgument, "not a physics snapshot (no HRCPHYS header)");
  }
  if (bytes.size() < 8 + 8 + 4) return Bad(Code::kDataLoss, "truncated");
  uint64_t h = kFnvOffset;
  Fnv(h, bytes.data(), bytes.size() - 8);
  Reader tail(bytes.data() + bytes.size() - 8, 8);
  uint64_t sum = 0;
  (void)tail.U64(sum);
  if (sum != h) return Bad(Code::kDataLoss, "checksum mismatch (truncated or corrupt)");

  Reader r(bytes.data() + 8, bytes.size() - 16);
  uint32_t version = 0, count = 0, has_time = 0;
  uint64_t fp = 0, steps_u = 0, time_u = 0;
  if (!r.U32(version) || !r.U64(fp) || !r.U64(steps_u) || !r.U32(has_time) || !r.U64(time_u) ||
      !r.U32(count)) {
    return Bad(Code::kDataLoss, "truncated header");
  }
  if (version != kVersion) {
    return Bad(Code::kInvalidArgument, "snapshot version " + std::to_string(version) +
                                           ", this build reads " + std::to_string(kVersion));
  }
  if (fp != Fingerprint() || count != order.size()) {
    return Bad(Code::kFailedPrecondition,
               "the snapshot is of another scene (fingerprint or body count differs): build the "
               "world with the same config and bodies first");
  }
  WorldState s;
  s.steps = static_cast<int64_t>(steps_u);
  s.has_last_time = has_time != 0;
  s.last_time_ns = static_cast<int64_t>(time_u);
  s.bodies.resize(count);
  auto id_of = [&](int32_t rk, int32_t& out) {
    if (rk < -1 || rk >= static_cast<int32_t>(count)) return false;
    out = rk < 0 ? -1 : static_cast<int32_t>(order[size_t(rk)]);
    return true;
  };
  for (uint32_t k = 0; k < count; ++k) {
    BodyState& b = s.bodies[order[k]];
    int32_t holder_rank = -1, release_rank = -1;
    if (!r.Transform(b.world) || !r.Transform(b.interp) || !r.Vec(b.lin) || !r.Vec(b.ang) ||
        !r.Vec(b.interp_lin) || !r.Vec(b.interp_ang) || !r.I32(b.activation) ||
        !r.F32(b.deactivation_time) || !r.U32(b.rest_steps) || !r.I32(holder_rank) ||
        !r.Transform(b.part_in_holder) || !r.I32(release_rank)) {
      return Bad(Code::kDataLoss, "truncated at body " + std::to_string(k));
    }
    if (!id_of(holder_rank, b.holder) || !id_of(release_rank, b.release_from)) {
      return Bad(Code::kInvalidArgument, "body " + std::to_string(k) + ": bad reference");
    }
  }
  if (r.at() != bytes.size() - 16) return Bad(Code::kInvalidArgument, "trailing bytes");
  for (size_t i = 0; i < s.bodies.size(); ++i) {
    const BodyState& b = s.bodies[i];
    if (b.holder < 0) continue;
    size_t hops = 0;
    for (int32_t c = b.holder; c >= 0 && hops <= count; c = s.bodies[size_t(c)].holder) ++hops;
    if (!bodies[i].IsPart() || hops > count) {
      return Bad(Code::kInvalidArgument,
                 "'" + bodies[i].spec.name + "' is held in a way Attach does not allow");
    }
  }
  return s;
}

}  // namespace hrc::sim
