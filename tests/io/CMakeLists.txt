# Mesh, rig and landmark file tests (host/io). They read the shared meshes from ../shared/data.
# Suites are named io*, so that `ctest -R io` selects them.
facexfer_add_test(io_test
  SOURCES obj_test.cpp gltf_test.cpp rig_test.cpp bad_input_test.cpp material_test.cpp
  LIBS facexfer_io
  TIMEOUT 120)
