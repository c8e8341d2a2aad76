// graspdb_client.hpp — header-only C++17 RAII wrapper over the C ABI (clients/c/graspdb_client.h).
//
//   graspdb::Client client("graspdb/query", std::chrono::milliseconds(1000));
//   graspdb::Request req("demo_mug", 5);
//   req.stable_only().object_pose({0.4f, 0.f, 0.8f}, {0.f, 0.f, 0.f, 1.f});
//   for (const graspdb_ReplyGrasp &g : client.query(req)) { ... }
//
// Transport failures and refused requests throw graspdb::Error (code() is the C return code:
// a protocol status > 0, or a negative GRASPDB_E_*). Link with libgraspdb_client.so.
#ifndef GRASPDB_CLIENT_HPP
#define GRASPDB_CLIENT_HPP

#include <array>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "graspdb_client.h"

namespace graspdb {

class Error : public std::runtime_error {
 public:
  Error(int32_t code, const std::string &what) : std::runtime_error(what), code_(code) {}
  int32_t code() const noexcept { return code_; }

 private:
  int32_t code_;
};

inline std::string describe(int32_t code) {
  switch (code) {
    case GRASPDB_UNKNOWN_OBJECT: return "unknown object";
    case GRASPDB_UNKNOWN_HAND: return "unknown hand";
    case GRASPDB_BAD_REQUEST: return "bad request";
    case GRASPDB_NOT_READY: return "not ready";
    case GRASPDB_UNKNOWN_PRESHAPE: return "unknown preshape";
    case GRASPDB_DAMAGED: return "damaged store records";
    case GRASPDB_E_INVALID_ARGUMENT: return "invalid argument";
    case GRASPDB_E_NO_SERVER: return "no query server running";
    case GRASPDB_E_TIMEOUT: return "timeout";
    case GRASPDB_E_IPC: return "iceoryx2 failure";
    case GRASPDB_E_PANIC: return "internal error";
    default: return "status " + std::to_string(code);
  }
}

// A grasps request with chainable setters over graspdb_QueryRequest.
class Request {
 public:
  Request(const std::string &object, uint32_t k) {
    std::memset(&raw_, 0, sizeof raw_);
    int32_t rc = graspdb_request_init(&raw_, object.c_str(), k);
    if (rc != 0) throw Error(rc, "object name `" + object + "` does not fit");
  }
  Request &hand(const std::string &name) { return set_name(raw_.hand, name, "hand"); }
  Request &preshape(const std::string &name) { return set_name(raw_.preshape, name, "preshape"); }
  Request &stable_only(bool on = true) {
    raw_.flags = on ? (raw_.flags | GRASPDB_FLAG_STABLE_ONLY) : (raw_.flags & ~GRASPDB_FLAG_STABLE_ONLY);
    return *this;
  }
  Request &min_epsilon(float e) {
    raw_.min_epsilon = e;
    return *this;
  }
  // World <- object; rotation [x, y, z, w].
  Request &object_pose(const std::array<float, 3> &t, const std::array<float, 4> &q) {
    std::memcpy(raw_.object_translation, t.data(), sizeof raw_.object_translation);
    std::memcpy(raw_.object_rotation, q.data(), sizeof raw_.object_rotation);
    return *this;
  }
  // Keep grasps whose approach direction is within max_angle (rad) of `axis` (world).
  Request &approach_cone(const std::array<float, 3> &axis, float max_angle) {
    std::memcpy(raw_.approach_axis, axis.data(), sizeof raw_.approach_axis);
    raw_.approach_max_angle = max_angle;
    raw_.flags |= GRASPDB_FLAG_APPROACH_CONE;
    return *this;
  }
  const graspdb_QueryRequest &raw() const noexcept { return raw_; }

 private:
  Request &set_name(char (&field)[GRASPDB_NAME_LEN], const std::string &name, const char *what) {
    if (name.size() >= GRASPDB_NAME_LEN || name.find('\0') != std::string::npos)
      throw Error(GRASPDB_E_INVALID_ARGUMENT, std::string(what) + " `" + name + "` does not fit");
    std::memset(field, 0, GRASPDB_NAME_LEN);
    std::memcpy(field, name.data(), name.size());
    return *this;
  }
  graspdb_QueryRequest raw_;
};

// A reply (owned copy): iterable over its valid grasps.
class Reply {
 public:
  const graspdb_QueryReply &raw() const noexcept { return *raw_; }
  const graspdb_ReplyGrasp *begin() const noexcept { return raw_->body.grasps; }
  const graspdb_ReplyGrasp *end() const noexcept {
    return raw_->body.grasps + (raw_->count < GRASPDB_MAX_K ? raw_->count : GRASPDB_MAX_K);
  }
  std::size_t size() const noexcept { return static_cast<std::size_t>(end() - begin()); }
  uint64_t generation() const noexcept { return raw_->generation; }
  // The served store's identity as the hyphenated UUID graspdb prints; "" when the reply
  // carries none (all zero: a server with nothing loaded). Compare it with generation() to
  // know that two replies come from the same store generation.
  std::string store_id() const { return store_id_of(raw_->store_id); }
  uint32_t matched() const noexcept { return raw_->matched; }

  static std::string store_id_of(const uint8_t (&id)[16]) {
    char text[37];
    return graspdb_store_id_format(id, text) ? std::string(text) : std::string();
  }

 private:
  friend class Client;
  Reply() : raw_(new graspdb_QueryReply()) {}
  std::unique_ptr<graspdb_QueryReply> raw_;  // 7.5 KB: on the heap, not the stack
};

struct Joint {
  std::string name;
  uint32_t joint_type;  // GRASPDB_JOINT_*
  float lower, upper;
  int32_t mimic;  // leader joint index or -1
  float mimic_multiplier, mimic_offset;
};

struct Hand {
  std::string name, root_link;
  std::vector<Joint> joints;        // wire order: the order of graspdb_ReplyGrasp::joints
  std::vector<std::string> preshapes;  // graspdb_ReplyGrasp::preshape_index indexes this
  std::vector<std::string> links;
  uint64_t generation;
  std::string store_id;  // as Reply::store_id()
};

inline std::string name_of(const char (&field)[GRASPDB_NAME_LEN]) {
  return std::string(field, strnlen(field, GRASPDB_NAME_LEN));
}

// One connection; closed when destroyed. Movable, not copyable; one thread at a time.
class Client {
 public:
  explicit Client(const std::string &service = "graspdb/query",
                  std::chrono::milliseconds timeout = std::chrono::milliseconds(1000),
                  uint32_t wait = GRASPDB_WAIT_SPIN) {
    graspdb_client *c = nullptr;
    int32_t rc = graspdb_client_open_with(service.c_str(), static_cast<uint32_t>(timeout.count()),
                                          wait, &c);
    if (rc != 0) throw Error(rc, "opening `" + service + "`: " + describe(rc));
    handle_.reset(c);
  }

  // The grasps of `req`; throws Error for a refused request or a transport failure.
  Reply query(const Request &req) {
    Reply r;
    int32_t rc = graspdb_client_query(handle_.get(), &req.raw(), r.raw_.get());
    if (rc != GRASPDB_OK) throw Error(rc, describe(rc));
    return r;
  }

  // The hand's joints, preshapes and links in wire order ("" = the default hand).
  Hand describe_hand(const std::string &hand = "") {
    Reply r;
    int32_t rc = graspdb_client_describe_hand(handle_.get(), hand.c_str(), r.raw_.get());
    if (rc != GRASPDB_OK) throw Error(rc, describe(rc));
    const graspdb_HandDescription &h = r.raw_->body.hand;
    Hand out{name_of(h.name), name_of(h.root_link), {}, {}, {}, r.raw_->generation,
             Reply::store_id_of(r.raw_->store_id)};
    for (uint32_t i = 0; i < h.joint_count && i < GRASPDB_MAX_JOINTS; i++) {
      const graspdb_HandJoint &j = h.joints[i];
      out.joints.push_back({name_of(j.name), j.joint_type, j.lower, j.upper, j.mimic,
                            j.mimic_multiplier, j.mimic_offset});
    }
    for (uint32_t i = 0; i < h.preshape_count && i < GRASPDB_MAX_PRESHAPES; i++)
      out.preshapes.push_back(name_of(h.preshapes[i]));
    for (uint32_t i = 0; i < h.link_count && i < GRASPDB_MAX_LINKS; i++)
      out.links.push_back(name_of(h.links[i]));
    return out;
  }

 private:
  struct Close {
    void operator()(graspdb_client *c) const noexcept { graspdb_client_close(c); }
  };
  std::unique_ptr<graspdb_client, Close> handle_;
};

}  // namespace graspdb

#endif  // GRASPDB_CLIENT_HPP
