# Mesh, rig and landmark file tests (host/io). They read the shared meshes from ../shared/data.
# Suites are named io*, so that `ctest -R io` selects them.
find_package(TinyGLTF REQUIRED)
facexfer_add_test(io_test
  SOURCES obj_test.cpp gltf_test.cpp rig_test.cpp bad_input_test.cpp material_test.cpp gltf_scene_test.cpp
  LIBS facexfer_io TinyGLTF::TinyGLTF
  TIMEOUT 120)
