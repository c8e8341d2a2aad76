// The best grasps of one object through the C++ wrapper, printed as JSON with the keys of
// `python -m graspdb_client query --json` (the fields the wire carries).
//
//   c++ -std=c++17 -I clients/c -I clients/cpp clients/cpp/example.cpp -L target/release
//       -lgraspdb_client -Wl,-rpath,$PWD/target/release -o graspdb_example_cpp
//   ./graspdb_example_cpp graspdb/query demo_mug 5 [--stable-only] [--hand H]
//       [--pose x y z qx qy qz qw] [--cone ax ay az max_angle_deg]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "graspdb_client.hpp"

static void floats(const float *v, int n) {
  std::printf("[");
  for (int i = 0; i < n; i++) std::printf("%s%.9g", i ? ", " : "", static_cast<double>(v[i]));
  std::printf("]");
}

int main(int argc, char **argv) {
  if (argc < 4) {
    std::cerr << "usage: " << argv[0] << " SERVICE OBJECT K [options]\n";
    return 2;
  }
  try {
    std::string object = argv[2];
    graspdb::Request req(object, static_cast<uint32_t>(std::atoi(argv[3])));
    std::string hand_name;
    bool posed = false;
    for (int i = 4; i < argc; i++) {
      std::string a = argv[i];
      if (a == "--stable-only") {
        req.stable_only();
      } else if (a == "--hand" && i + 1 < argc) {
        hand_name = argv[++i];
        req.hand(hand_name);
      } else if (a == "--pose" && i + 7 < argc) {
        std::array<float, 3> t{};
        std::array<float, 4> q{};
        for (auto &v : t) v = std::strtof(argv[++i], nullptr);
        for (auto &v : q) v = std::strtof(argv[++i], nullptr);
        req.object_pose(t, q);
        posed = true;
      } else if (a == "--cone" && i + 4 < argc) {
        std::array<float, 3> axis{};
        for (auto &v : axis) v = std::strtof(argv[++i], nullptr);
        float deg = std::strtof(argv[++i], nullptr);
        req.approach_cone(axis, static_cast<float>(deg * M_PI / 180.0));
      } else {
        std::cerr << "unknown argument " << a << "\n";
        return 2;
      }
    }
    graspdb::Client client(argv[1], std::chrono::milliseconds(2000));
    graspdb::Reply reply = client.query(req);
    graspdb::Hand hand = client.describe_hand(hand_name);
    std::printf("{\"object\": \"%s\", \"hand\": \"%s\", \"generation\": %llu, ", object.c_str(),
                hand.name.c_str(), static_cast<unsigned long long>(reply.generation()));
    const std::string store_id = reply.store_id();
    if (store_id.empty())
      std::printf("\"store_id\": null, ");
    else
      std::printf("\"store_id\": \"%s\", ", store_id.c_str());
    std::printf("\"frame_id\": \"%s\", \"hand_base_link\": \"%s\", \"grasps\": [",
                posed ? "world" : object.c_str(), hand.root_link.c_str());
    bool first = true;
    for (const graspdb_ReplyGrasp &g : reply) {
      std::printf("%s{\"rank\": %u, \"grasp_id\": %llu, \"preshape\": \"%s\", \"pose\": "
                  "{\"translation\": ",
                  first ? "" : ", ", g.rank, static_cast<unsigned long long>(g.grasp_id),
                  graspdb::name_of(g.preshape).c_str());
      first = false;
      floats(g.translation, 3);
      std::printf(", \"rotation\": ");
      floats(g.rotation, 4);
      std::printf("}, \"joints\": {");
      for (std::size_t j = 0; j < hand.joints.size() && j < reply.raw().joint_count; j++)
        std::printf("%s\"%s\": %.9g", j ? ", " : "", hand.joints[j].name.c_str(),
                    static_cast<double>(g.joints[j]));
      std::printf("}, \"dissimilarity\": %.9g, \"epsilon\": %.9g, \"stable\": %s, \"approach\": ",
                  static_cast<double>(g.dissimilarity), static_cast<double>(g.epsilon),
                  g.stable ? "true" : "false");
      floats(g.approach, 3);
      std::printf("}");
    }
    std::printf("]}\n");
  } catch (const graspdb::Error &e) {
    std::cerr << "graspdb: " << e.what() << " (" << e.code() << ")\n";
    return e.code() > 0 ? 1 : 2;
  }
  return 0;
}
