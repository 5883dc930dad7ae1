// make_skinned_character OUT.glb [--turned]: Lee Perry-Smith (../shared/data) as a skinned
// character (tests/common/skinned_character.h), for the client tests of `facexfer transfer`
// onto a character it writes back whole.
#include <cstdio>
#include <cstring>

#include "host/io/rig.h"
#include "tests/common/skinned_character.h"
#include "tests/common/test_data.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: make_skinned_character OUT.glb [--turned]\n");
    return 2;
  }
  auto face = facexfer::io::load_rig(facexfer::testing::data_path("lee-perry-smith/LeePerrySmith.obj"));
  if (!face.ok()) {
    std::fprintf(stderr, "make_skinned_character: %s\n", face.status().message().c_str());
    return 1;
  }
  const std::string err =
      facexfer::testing::write_skinned_character(*face, argv[1], argc > 2 && std::strcmp(argv[2], "--turned") == 0);
  if (!err.empty()) {
    std::fprintf(stderr, "make_skinned_character: %s\n", err.c_str());
    return 1;
  }
  return 0;
}
