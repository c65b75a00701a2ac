// sim/physics/physics_world.h — a deterministic rigid-body world for the simulated table cell:
// static furniture, dynamic parts (tabletop, legs), kinematic bodies moved by their controllers
// (robot links, grippers, a person's forearms and hands) and parts held by a gripper or a hand.
// Bullet does the physics behind a pimpl: this header includes no Bullet header, so a world
// plugin that uses it compiles none. Design, determinism rules and figures:
// sim/physics/README.md.
//
// Determinism contract (README, "Determinism"): the same config and the same sequence of calls
// give the same StateHash() bit for bit, run after run, in a fresh process and on another
// x86-64 machine running the same binaries. Time is an argument (integer nanoseconds of
// virtual time); nothing reads a clock. The order in which bodies are added does not matter:
// Bullet sees them in the order of their names (unique), whatever order AddBody was called in.
//
// Thread contract: not thread-safe. One thread at a time (the world plugin's own thread,
// docs/architecture.md "The world protocol") calls every member.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hrc/status.hpp"

namespace hrc::sim {

// Errors are values of the project's own types (hrc/status.hpp): a fallible call returns
// hrc::Status or hrc::Result<T>, with kInvalidArgument (a bad config, spec, pose or time: fix
// the call), kFailedPrecondition (the world's state does not allow it, e.g. the part is held;
// a snapshot of another scene) or kDataLoss (a snapshot that is truncated or corrupt).

// A body's handle: the index of its AddBody call (0, 1, 2, ...) in this world.
enum class BodyId : uint32_t {};

// Poses are rigid transforms in the cell frame (metres; z up, gravity along -z by default).
using Pose = Eigen::Isometry3d;

struct Shape {
  enum class Kind { kBox, kCylinder, kCapsule };
  Kind kind = Kind::kBox;
  Eigen::Vector3d half_extents{0.05, 0.05, 0.05};  // box: half sizes along x, y, z (all > 0)
  double radius = 0.02;       // cylinder, capsule (> 0)
  double half_length = 0.1;   // cylinder: half height along local z; capsule: half the
                              // distance between its two sphere centres, along local z (> 0)

  static Shape Box(const Eigen::Vector3d& half_extents);
  static Shape Cylinder(double radius, double half_height);
  static Shape Capsule(double radius, double half_length);
};

struct BodySpec {
  std::string name;       // unique in the world, not empty: the body's canonical order
  Shape shape;
  double mass_kg = 0;     // 0: static (never moves). Ignored when kinematic. Default: 0
  bool kinematic = false; // moved by the caller (SetKinematicPose): robot links, hands.
                          // Default: false
  double friction = 0.5;           // Coulomb coefficient, >= 0. Default: 0.5
  double rolling_friction = 0.0;   // >= 0. Default: 0
  double restitution = 0.0;        // 0..1. Default: 0
  double linear_damping = 0.0;     // 0..1 (fraction of velocity lost per second). Default: 0
  double angular_damping = 0.0;    // 0..1. Default: 0
  Pose pose = Pose::Identity();    // initial pose
};

struct PhysicsConfig {
  int rate_hz = 240;            // fixed steps per simulated second, 1..100000. Step k ends at
                                // floor(k * 1e9 / rate_hz) ns. Default: 240
  Eigen::Vector3d gravity{0, 0, -9.81};  // m/s^2. Default: (0, 0, -9.81)
  double half_extent_m = 8;     // the world is the cube |x|, |y|, |z| <= this (the broadphase's
                                // bounds; a body outside still moves, but collides as if at the
                                // edge). > 0. Default: 8
  int solver_iterations = 10;   // sequential-impulse iterations per step, 1..1000. Default: 10
  bool warm_starting = true;    // start each step's impulses from the last step's. Default: true
  double collision_margin_m = 0.002;  // Bullet's margin for boxes and cylinders (inside the
                                      // shape: surfaces stay where the geometry says; edges are
                                      // rounded by it). Capped at a quarter of the shape's
                                      // smallest half size. > 0. Default: 0.002
  double sleep_linear_mps = 0.01;     // Bullet puts a dynamic body to sleep after 2 s below
  double sleep_angular_rps = 0.05;    // both speeds (0: never). Default: 0.01 m/s, 0.05 rad/s
  double rest_linear_mps = 0.005;     // IsResting: both speeds below these for rest_time_ns,
  double rest_angular_rps = 0.05;     // or asleep. Default: 0.005 m/s, 0.05 rad/s
  int64_t rest_time_ns = 250'000'000; // Default: 0.25 s
  double contact_distance_m = 0.001;  // Contacts(): points closer than this count. Default: 1 mm
};

struct Velocity {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();   // of the centre of mass, m/s
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();  // rad/s, in the cell frame
};

struct Contact {
  BodyId other{};             // the body touched
  Eigen::Vector3d point;      // on the queried body's surface, cell frame
  Eigen::Vector3d normal;     // from the other body towards the queried one
  double distance_m = 0;      // < 0: penetration
};

struct RayHit {
  BodyId body{};
  Eigen::Vector3d point;
  Eigen::Vector3d normal;
  double fraction = 0;  // along from -> to, 0..1
};

class PhysicsWorld {
 public:
  // Aborts on a config outside its documented ranges (a developer's mistake: the plugin checks
  // its config section first, with ValidateConfig).
  explicit PhysicsWorld(const PhysicsConfig& config);
  ~PhysicsWorld();
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;
  PhysicsWorld(PhysicsWorld&&) noexcept;
  PhysicsWorld& operator=(PhysicsWorld&&) noexcept;

  // kInvalidArgument naming the field when out of range.
  static Status ValidateConfig(const PhysicsConfig& config);

  // Adds a body; ids count up from 0 in call order. kInvalidArgument (naming the body and the
  // field) on an empty or duplicate name, a non-positive size, negative mass, friction or
  // damping, restitution outside 0..1, or a pose whose rotation is not orthonormal. Adding a
  // body after the world has stepped rebuilds the Bullet world as Snapshot does.
  Result<BodyId> AddBody(const BodySpec& spec);

  // Moves a kinematic body. The body (and what it holds) is there at
  // once (Pose returns it); over the next step it moves with the velocity that takes it from
  // where it was at the last step to here, so contacts push parts correctly. kInvalidArgument
  // for a dynamic body or a held part (they move by physics or with their holder).
  Status SetKinematicPose(BodyId id, const Pose& pose);

  // The part follows its holder rigidly at `part_in_holder` (the part's pose in the holder's
  // frame; the part is moved there at once, without velocity), or where it is now relative to
  // the holder. While held the part is kinematic (it pushes what it meets, is not pushed, and
  // does not collide with static bodies or its holder). The holder may be kinematic, dynamic
  // (the part follows it after each step) or itself held (a leg screwed into a tabletop the
  // robot holds): holders are moved before what they hold. kFailedPrecondition if the part is
  // not dynamic, is already held, or holds the holder (a cycle); kInvalidArgument for
  // part == holder.
  Status Attach(BodyId part, BodyId holder, const Pose& part_in_holder);
  Status AttachAsIs(BodyId part, BodyId holder);
  // The part is dynamic again, with its holder's velocity at the part (v + w x r, w). It does
  // not collide with its former holder until their bounding boxes separate (no pop when a
  // gripper that still touches it opens). kFailedPrecondition if it is not held.
  Status Detach(BodyId part);
  std::optional<BodyId> HolderOf(BodyId part) const;

  // Steps n whole fixed steps.
  void Step(int64_t n = 1);
  // Steps to floor(t * rate_hz / 1e9) steps since the start, so a t between two step times
  // leaves its remainder for the next call. Returns the number of steps taken.
  // kInvalidArgument if t is before the last AdvanceTo's t.
  Result<int64_t> AdvanceTo(int64_t virtual_time_ns);
  int64_t StepCount() const;
  int64_t StepNs(int64_t step) const;  // floor(step * 1e9 / rate_hz): when step `step` ends
  double StepSeconds() const;          // 1 / rate_hz

  size_t BodyCount() const;
  const BodySpec& Spec(BodyId id) const;  // aborts on an unknown id (ids come from AddBody)
  std::optional<BodyId> Find(const std::string& name) const;
  Pose PoseOf(BodyId id) const;
  Velocity VelocityOf(BodyId id) const;
  // Static: always. Kinematic or held: did not move over the last step. Dynamic: asleep, or
  // below the rest speeds for rest_time_ns.
  bool IsResting(BodyId id) const;

  // The bodies touching `id` (one entry per other body, its deepest point; closer than
  // contact_distance_m), as of the last step, ordered by the other body's name.
  std::vector<Contact> Contacts(BodyId id) const;
  bool Touching(BodyId a, BodyId b) const;
  // The first body the segment from -> to meets, if any (`ignore`: a body to see through,
  // e.g. the camera's own mount).
  std::optional<RayHit> RayCast(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                std::optional<BodyId> ignore = std::nullopt) const;

  // FNV-1a (64 bit) over every body's pose and velocity as Bullet holds them (float bytes),
  // bodies in name order (README, "State hash").
  uint64_t StateHash() const;
  // A fingerprint of the config and the bodies' specs (names, shapes, masses, materials;
  // not their poses): a snapshot restores only into a world with the same fingerprint.
  uint64_t SceneFingerprint() const;

  // The dynamic state as bytes (README, "Snapshot format"): every body's pose, velocity and
  // sleep state, the holds, the pending kinematic motion, the step count. Snapshot() then
  // rebuilds this world's Bullet objects from those bytes — the same rebuild Restore does —
  // so this world stepping on and a world restored from the bytes step identically (Bullet's
  // contact caches start empty in both). It is therefore a call that changes what follows.
  std::vector<uint8_t> Snapshot();
  // Replaces the dynamic state. The world must have the snapshot's SceneFingerprint (built
  // with the same config and bodies): kFailedPrecondition if not, kDataLoss if the bytes are
  // truncated or corrupt (checksum), kInvalidArgument if they are not a snapshot. On error
  // the world is unchanged.
  Status Restore(const std::vector<uint8_t>& bytes);

 private:
  friend class CellWorld;  // world_internal.h: Bullet's world, calling back into Impl
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hrc::sim
