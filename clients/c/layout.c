/* Prints the layout of every wire type of graspdb_client.h, one `Type field offset size` line
 * per field and `Type __size__ size alignment` per type, then every code constant as
 * `code NAME value`; tests/c_clients.rs compares them with the Rust layout (offset_of!) and
 * constants. Each type's block names the type once, as T. */
#include <stdalign.h>
#include <stddef.h>
#include <stdio.h>

#include "graspdb_client.h"

#define STR_(x) #x
#define STR(x) STR_(x)
#define F(f) printf("%s %s %zu %zu\n", STR(T), #f, offsetof(T, f), sizeof(((T *)0)->f))
#define S() printf("%s __size__ %zu %zu\n", STR(T), sizeof(T), alignof(T))
#define C(c) printf("code %s %lld\n", #c, (long long)(c))

int main(void) {
#define T graspdb_QueryRequest
  S();
  F(version); F(flags); F(request_id); F(object); F(hand); F(preshape); F(k); F(min_epsilon);
  F(object_translation); F(object_rotation); F(approach_axis); F(approach_max_angle); F(kind);
#undef T
#define T graspdb_QueryReply
  S();
  F(version); F(status); F(request_id); F(generation); F(detail); F(count); F(matched);
  F(joint_count); F(kind); F(reserved); F(store_id); F(body);
#undef T
#define T graspdb_ReplyGrasp
  S();
  F(grasp_id); F(rank); F(preshape_index); F(preshape); F(translation); F(rotation); F(joints);
  F(dissimilarity); F(epsilon); F(stable); F(contact_count); F(approach);
#undef T
#define T graspdb_HandDescription
  S();
  F(name); F(root_link); F(joint_count); F(preshape_count); F(link_count); F(reserved);
  F(joints); F(preshapes); F(links);
#undef T
#define T graspdb_HandJoint
  S();
  F(name); F(joint_type); F(lower); F(upper); F(mimic); F(mimic_multiplier); F(mimic_offset);
#undef T
  C(GRASPDB_PROTOCOL_VERSION); C(GRASPDB_NAME_LEN); C(GRASPDB_MAX_K); C(GRASPDB_MAX_JOINTS);
  C(GRASPDB_MAX_PRESHAPES); C(GRASPDB_MAX_LINKS);
  C(GRASPDB_FLAG_STABLE_ONLY); C(GRASPDB_FLAG_APPROACH_CONE); C(GRASPDB_FLAG_NOTIFY_REPLY);
  C(GRASPDB_KIND_GRASPS); C(GRASPDB_KIND_DESCRIBE_HAND);
  C(GRASPDB_JOINT_REVOLUTE); C(GRASPDB_JOINT_PRISMATIC); C(GRASPDB_JOINT_FIXED);
  C(GRASPDB_OK); C(GRASPDB_UNKNOWN_OBJECT); C(GRASPDB_UNKNOWN_HAND); C(GRASPDB_BAD_REQUEST);
  C(GRASPDB_NOT_READY); C(GRASPDB_UNKNOWN_PRESHAPE); C(GRASPDB_DAMAGED);
  C(GRASPDB_DAMAGED_GRASPS); C(GRASPDB_DAMAGED_HAND); C(GRASPDB_DAMAGED_OBJECT);
  C(GRASPDB_E_INVALID_ARGUMENT); C(GRASPDB_E_NO_SERVER); C(GRASPDB_E_TIMEOUT); C(GRASPDB_E_IPC);
  C(GRASPDB_E_PANIC);
  return 0;
}
