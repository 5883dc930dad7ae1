# facexfer_io: mesh, rig and landmark files (OBJ, glTF/GLB, JSON sidecars). No OpenCV, no dlib:
# everything that only reads or writes files links this and facexfer_core.
#
# tinygltf: Debian's libtinygltf-dev ships the implementation compiled as libtinygltf.so (built
# against the system stb and nlohmann-json), so we link it instead of compiling
# TINYGLTF_IMPLEMENTATION ourselves. Imported targets' include folders are SYSTEM includes, so
# their headers stay outside our -Werror warnings.
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

file(GLOB FACEXFER_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(facexfer_io STATIC ${FACEXFER_IO_SOURCES})
# nlohmann_json is public because the CLI's `--json` outputs use it too; tinygltf stays private
# (no public header shows its types).
target_link_libraries(facexfer_io
  PUBLIC facexfer_core nlohmann_json::nlohmann_json
  PRIVATE TinyGLTF::TinyGLTF Threads::Threads facexfer_warnings)
