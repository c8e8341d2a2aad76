/* Prints the layout of every wire type of graspdb_client.h, one `Type field offset size` line
 * per field and `Type __size__ size alignment` per type; tests/c_clients.rs compares it with
 * the Rust layout (offset_of!). */
#include <stdalign.h>
#include <stddef.h>
#include <stdio.h>

#include "graspdb_client.h"

#define F(T, f) printf("%s %s %zu %zu\n", #T, #f, offsetof(T, f), sizeof(((T *)0)->f))
#define S(T) printf("%s __size__ %zu %zu\n", #T, sizeof(T), alignof(T))

int main(void) {
  S(graspdb_QueryRequest);
  F(graspdb_QueryRequest, version); F(graspdb_QueryRequest, flags);
  F(graspdb_QueryRequest, request_id); F(graspdb_QueryRequest, object);
  F(graspdb_QueryRequest, hand); F(graspdb_QueryRequest, preshape);
  F(graspdb_QueryRequest, k); F(graspdb_QueryRequest, min_epsilon);
  F(graspdb_QueryRequest, object_translation); F(graspdb_QueryRequest, object_rotation);
  F(graspdb_QueryRequest, approach_axis); F(graspdb_QueryRequest, approach_max_angle);
  F(graspdb_QueryRequest, kind);
  S(graspdb_QueryReply);
  F(graspdb_QueryReply, version); F(graspdb_QueryReply, status);
  F(graspdb_QueryReply, request_id); F(graspdb_QueryReply, generation);
  F(graspdb_QueryReply, detail); F(graspdb_QueryReply, count); F(graspdb_QueryReply, matched);
  F(graspdb_QueryReply, joint_count); F(graspdb_QueryReply, kind);
  F(graspdb_QueryReply, reserved); F(graspdb_QueryReply, store_id); F(graspdb_QueryReply, body);
  S(graspdb_ReplyGrasp);
  F(graspdb_ReplyGrasp, grasp_id); F(graspdb_ReplyGrasp, rank);
  F(graspdb_ReplyGrasp, preshape_index); F(graspdb_ReplyGrasp, preshape);
  F(graspdb_ReplyGrasp, translation); F(graspdb_ReplyGrasp, rotation);
  F(graspdb_ReplyGrasp, joints); F(graspdb_ReplyGrasp, dissimilarity);
  F(graspdb_ReplyGrasp, epsilon); F(graspdb_ReplyGrasp, stable);
  F(graspdb_ReplyGrasp, contact_count); F(graspdb_ReplyGrasp, approach);
  S(graspdb_HandDescription);
  F(graspdb_HandDescription, name); F(graspdb_HandDescription, root_link);
  F(graspdb_HandDescription, joint_count); F(graspdb_HandDescription, preshape_count);
  F(graspdb_HandDescription, link_count); F(graspdb_HandDescription, reserved);
  F(graspdb_HandDescription, joints); F(graspdb_HandDescription, preshapes);
  F(graspdb_HandDescription, links);
  S(graspdb_HandJoint);
  F(graspdb_HandJoint, name); F(graspdb_HandJoint, joint_type); F(graspdb_HandJoint, lower);
  F(graspdb_HandJoint, upper); F(graspdb_HandJoint, mimic);
  F(graspdb_HandJoint, mimic_multiplier); F(graspdb_HandJoint, mimic_offset);
  return 0;
}
