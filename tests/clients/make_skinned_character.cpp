// make_skinned_character OUT.glb [--turned] [--own-morph] [--face MESH]: Lee Perry-Smith
// (../shared/data; --face: another mesh, e.g. a remeshed person of `facexfer evaluate --export`) as a
// skinned character (tests/common/skinned_character.h; --own-morph: with a morph target of its
// own and an animation of its weight), for the client tests of `facexfer transfer` onto a
// character it writes back whole.
#include <cstdio>
#include <cstring>

#include "host/io/rig.h"
#include "tests/common/skinned_character.h"
#include "tests/common/test_data.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: make_skinned_character OUT.glb [--turned] [--own-morph] [--face MESH]\n");
    return 2;
  }
  bool turned = false, own_morph = false;
  std::string face_path = facexfer::testing::data_path("lee-perry-smith/LeePerrySmith.obj").string();
  for (int i = 2; i < argc; ++i) {
    if (std::strcmp(argv[i], "--turned") == 0) {
      turned = true;
    } else if (std::strcmp(argv[i], "--own-morph") == 0) {
      own_morph = true;
    } else if (std::strcmp(argv[i], "--face") == 0 && i + 1 < argc) {
      face_path = argv[++i];
    } else {
      std::fprintf(stderr, "make_skinned_character: unknown option '%s'\n", argv[i]);
      return 2;
    }
  }
  auto face = facexfer::io::load_rig(face_path);
  if (!face.ok()) {
    std::fprintf(stderr, "make_skinned_character: %s\n", face.status().message().c_str());
    return 1;
  }
  const std::string err = facexfer::testing::write_skinned_character(*face, argv[1], turned, own_morph);
  if (!err.empty()) {
    std::fprintf(stderr, "make_skinned_character: %s\n", err.c_str());
    return 1;
  }
  return 0;
}
