/* The best grasps of one object from a running `graspdb serve`, printed as JSON with the keys
 * of `python -m graspdb_client query --json` (the fields the wire carries).
 *
 *   cc -I clients/c clients/c/example.c -L target/release -lgraspdb_client \
 *      -Wl,-rpath,$PWD/target/release -o graspdb_example
 *   ./graspdb_example graspdb/query demo_mug 5 [--stable-only] [--hand H] \
 *      [--pose x y z qx qy qz qw] [--cone ax ay az max_angle_deg]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "graspdb_client.h"

static void print_floats(const float *v, int n) {
  printf("[");
  for (int i = 0; i < n; i++) printf("%s%.9g", i ? ", " : "", (double)v[i]);
  printf("]");
}

int main(int argc, char **argv) {
  if (argc < 4) {
    fprintf(stderr, "usage: %s SERVICE OBJECT K [--stable-only] [--hand H] "
                    "[--pose x y z qx qy qz qw] [--cone ax ay az deg]\n", argv[0]);
    return 2;
  }
  static graspdb_QueryRequest req;
  static graspdb_QueryReply rep, hand;
  if (graspdb_request_init(&req, argv[2], (uint32_t)atoi(argv[3])) != 0) {
    fprintf(stderr, "bad object name\n");
    return 2;
  }
  const char *hand_name = NULL;
  int posed = 0;
  for (int i = 4; i < argc; i++) {
    if (!strcmp(argv[i], "--stable-only")) {
      req.flags |= GRASPDB_FLAG_STABLE_ONLY;
    } else if (!strcmp(argv[i], "--hand") && i + 1 < argc) {
      hand_name = argv[++i];
      snprintf(req.hand, sizeof req.hand, "%s", hand_name);
    } else if (!strcmp(argv[i], "--pose") && i + 7 < argc) {
      for (int j = 0; j < 3; j++) req.object_translation[j] = strtof(argv[++i], NULL);
      for (int j = 0; j < 4; j++) req.object_rotation[j] = strtof(argv[++i], NULL);
      posed = 1;
    } else if (!strcmp(argv[i], "--cone") && i + 4 < argc) {
      for (int j = 0; j < 3; j++) req.approach_axis[j] = strtof(argv[++i], NULL);
      req.approach_max_angle = (float)(strtod(argv[++i], NULL) * M_PI / 180.0);
      req.flags |= GRASPDB_FLAG_APPROACH_CONE;
    } else {
      fprintf(stderr, "unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  graspdb_client *c = NULL;
  int32_t rc = graspdb_client_open(argv[1], 2000, &c);
  if (rc != 0) {
    fprintf(stderr, "open: %d\n", rc);
    return 2;
  }
  rc = graspdb_client_query(c, &req, &rep);
  if (rc == GRASPDB_OK) rc = graspdb_client_describe_hand(c, hand_name, &hand);
  graspdb_client_close(c);
  if (rc != GRASPDB_OK) {
    fprintf(stderr, "the service answered %d (detail %u)\n", rc, rep.detail);
    return rc > 0 ? 1 : 2;
  }
  const graspdb_HandDescription *h = &hand.body.hand;
  char store_id[37];
  printf("{\"object\": \"%s\", \"hand\": \"%s\", \"generation\": %llu, ", argv[2], h->name,
         (unsigned long long)rep.generation);
  if (graspdb_store_id_format(rep.store_id, store_id))
    printf("\"store_id\": \"%s\", ", store_id);
  else
    printf("\"store_id\": null, ");
  printf("\"frame_id\": \"%s\", \"hand_base_link\": \"%s\", \"grasps\": [",
         posed ? "world" : argv[2], h->root_link);
  for (uint32_t i = 0; i < rep.count && i < GRASPDB_MAX_K; i++) {
    const graspdb_ReplyGrasp *g = &rep.body.grasps[i];
    printf("%s{\"rank\": %u, \"grasp_id\": %llu, \"preshape\": \"%s\", ", i ? ", " : "", g->rank,
           (unsigned long long)g->grasp_id, g->preshape);
    printf("\"pose\": {\"translation\": ");
    print_floats(g->translation, 3);
    printf(", \"rotation\": ");
    print_floats(g->rotation, 4);
    printf("}, \"joints\": {");
    for (uint32_t j = 0; j < rep.joint_count && j < h->joint_count && j < GRASPDB_MAX_JOINTS; j++)
      printf("%s\"%s\": %.9g", j ? ", " : "", h->joints[j].name, (double)g->joints[j]);
    printf("}, \"dissimilarity\": %.9g, \"epsilon\": %.9g, \"stable\": %s, \"approach\": ",
           (double)g->dissimilarity, (double)g->epsilon, g->stable ? "true" : "false");
    print_floats(g->approach, 3);
    printf("}");
  }
  printf("]}\n");
  return 0;
}
