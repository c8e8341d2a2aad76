/* graspdb_client.h — the C ABI of the graspdb query client (protocol version 3).
 *
 * Link with libgraspdb_client.so (the cdylib of the `client` crate:
 * `cargo build --release -p graspdb-client` puts it in target/release/). The wire types are
 * docs/protocol.md's; a test compiles clients/c/layout.c and compares every offsetof/sizeof
 * with the Rust layout.
 *
 * Every function returns the reply's protocol status (0 ok, 1 unknown object, 2 unknown hand,
 * 3 bad request, 4 not ready, 5 unknown preshape, 6 damaged) or a negative GRASPDB_E_* code
 * for a failure that is not a reply. No panic crosses this boundary. A client handle is not
 * thread-safe: use one per thread.
 */
#ifndef GRASPDB_CLIENT_H
#define GRASPDB_CLIENT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define GRASPDB_PROTOCOL_VERSION 3u
#define GRASPDB_NAME_LEN 64
#define GRASPDB_MAX_K 32
#define GRASPDB_MAX_JOINTS 24
#define GRASPDB_MAX_PRESHAPES 16
#define GRASPDB_MAX_LINKS 32

/* Request flags. */
#define GRASPDB_FLAG_STABLE_ONLY (1u << 0)
#define GRASPDB_FLAG_APPROACH_CONE (1u << 1)
#define GRASPDB_FLAG_NOTIFY_REPLY (1u << 2)

/* Request kinds. */
#define GRASPDB_KIND_GRASPS 0u
#define GRASPDB_KIND_DESCRIBE_HAND 1u

/* Joint types. */
#define GRASPDB_JOINT_REVOLUTE 0u
#define GRASPDB_JOINT_PRISMATIC 1u
#define GRASPDB_JOINT_FIXED 2u

/* Reply statuses (non-negative returns). */
#define GRASPDB_OK 0
#define GRASPDB_UNKNOWN_OBJECT 1
#define GRASPDB_UNKNOWN_HAND 2
#define GRASPDB_BAD_REQUEST 3
#define GRASPDB_NOT_READY 4
#define GRASPDB_UNKNOWN_PRESHAPE 5
#define GRASPDB_DAMAGED 6

/* The reply's detail with GRASPDB_DAMAGED: which stored record is damaged. */
#define GRASPDB_DAMAGED_GRASPS 1u /* the grasps of that object and hand */
#define GRASPDB_DAMAGED_HAND 2u   /* the hand's model */
#define GRASPDB_DAMAGED_OBJECT 3u /* the object's record */

/* Transport errors (negative returns). */
#define GRASPDB_E_INVALID_ARGUMENT (-1) /* null pointer, name not UTF-8 or too long, bad mode */
#define GRASPDB_E_NO_SERVER (-2)        /* no query server runs on the service */
#define GRASPDB_E_TIMEOUT (-3)          /* no reply within the timeout */
#define GRASPDB_E_IPC (-4)              /* an iceoryx2 failure */
#define GRASPDB_E_PANIC (-5)            /* a library bug caught at the boundary */

/* Wait modes of graspdb_client_open_with. */
#define GRASPDB_WAIT_SPIN 0u
#define GRASPDB_WAIT_BLOCK 1u
#define GRASPDB_WAIT_HYBRID 2u

typedef struct graspdb_QueryRequest {
  uint32_t version, flags;
  uint64_t request_id;
  char object[GRASPDB_NAME_LEN], hand[GRASPDB_NAME_LEN], preshape[GRASPDB_NAME_LEN];
  uint32_t k;
  float min_epsilon;
  float object_translation[3], object_rotation[4]; /* world <- object, rotation [x, y, z, w] */
  float approach_axis[3], approach_max_angle;       /* world axis, half-angle (rad) */
  uint32_t kind;
} graspdb_QueryRequest; /* 264 bytes, alignment 8 */

typedef struct graspdb_ReplyGrasp {
  uint64_t grasp_id; /* preshape_index << 32 | position in that preshape's stored list */
  uint32_t rank, preshape_index;
  char preshape[GRASPDB_NAME_LEN];
  float translation[3], rotation[4]; /* world <- hand base link, rotation [x, y, z, w], w >= 0 */
  float joints[GRASPDB_MAX_JOINTS];  /* the hand description's joint order */
  float dissimilarity, epsilon;
  uint32_t stable, contact_count;
  float approach[3]; /* unit approach direction in the world */
} graspdb_ReplyGrasp; /* 232 bytes, alignment 8 */

typedef struct graspdb_HandJoint {
  char name[GRASPDB_NAME_LEN];
  uint32_t joint_type; /* GRASPDB_JOINT_*: revolute (rad), prismatic (m), fixed (always 0) */
  float lower, upper;
  int32_t mimic; /* index of the leader joint, or -1 */
  float mimic_multiplier, mimic_offset;
} graspdb_HandJoint; /* 88 bytes */

typedef struct graspdb_HandDescription {
  char name[GRASPDB_NAME_LEN], root_link[GRASPDB_NAME_LEN];
  uint32_t joint_count, preshape_count, link_count, reserved;
  graspdb_HandJoint joints[GRASPDB_MAX_JOINTS];
  char preshapes[GRASPDB_MAX_PRESHAPES][GRASPDB_NAME_LEN];
  char links[GRASPDB_MAX_LINKS][GRASPDB_NAME_LEN];
} graspdb_HandDescription; /* 5328 bytes */

typedef union graspdb_ReplyBody {
  graspdb_ReplyGrasp grasps[GRASPDB_MAX_K]; /* kind 0 */
  graspdb_HandDescription hand;             /* kind 1 */
} graspdb_ReplyBody;

typedef struct graspdb_QueryReply {
  uint32_t version, status;
  uint64_t request_id, generation;
  uint32_t detail, count, matched, joint_count, kind, reserved;
  uint8_t store_id[16]; /* the served store's UUID, in every reply; all zero only with status 4 */
  graspdb_ReplyBody body;
} graspdb_QueryReply; /* 7488 bytes, alignment 8 */

/* Writes `id` (a reply's store_id) as the hyphenated UUID graspdb prints ("xxxxxxxx-xxxx-xxxx-
 * xxxx-xxxxxxxxxxxx", the bytes in order, lowercase) into `out` (37 bytes with the NUL).
 * Returns 1, or 0 with `out` empty when `id` is all zero (a server with nothing loaded).
 * Compare two replies' stores with memcmp of the 16 bytes. */
static inline int graspdb_store_id_format(const uint8_t id[16], char out[37]) {
  static const char hex[] = "0123456789abcdef";
  int any = 0, o = 0;
  for (int i = 0; i < 16; i++) any |= id[i];
  if (!any) {
    out[0] = '\0';
    return 0;
  }
  for (int i = 0; i < 16; i++) {
    if (i == 4 || i == 6 || i == 8 || i == 10) out[o++] = '-';
    out[o++] = hex[id[i] >> 4];
    out[o++] = hex[id[i] & 15];
  }
  out[o] = '\0';
  return 1;
}

/* The opaque client. */
typedef struct graspdb_client graspdb_client;

/* Opens a spinning client on `service` (NULL = "graspdb/query"); `*out` is set on success. */
int32_t graspdb_client_open(const char *service, uint32_t timeout_ms, graspdb_client **out);
/* As graspdb_client_open with a GRASPDB_WAIT_* mode. */
int32_t graspdb_client_open_with(const char *service, uint32_t timeout_ms, uint32_t wait,
                                 graspdb_client **out);
/* Sends `request` (request_id is the client's own) and copies the reply into `reply`. */
int32_t graspdb_client_query(graspdb_client *client, const graspdb_QueryRequest *request,
                             graspdb_QueryReply *reply);
/* The description of `hand` (NULL or "" = the default hand) in reply->body.hand. */
int32_t graspdb_client_describe_hand(graspdb_client *client, const char *hand,
                                     graspdb_QueryReply *reply);
/* A request for the best k grasps of `object`, default hand, no filter, object at the origin. */
int32_t graspdb_request_init(graspdb_QueryRequest *request, const char *object, uint32_t k);
/* Closes a client (NULL is ignored). */
void graspdb_client_close(graspdb_client *client);
/* The protocol version the library speaks. */
uint32_t graspdb_protocol_version(void);

#ifdef __cplusplus
}
#endif

#endif /* GRASPDB_CLIENT_H */
