# facexfer_transfer: the transfer stage (DESIGN §4) - the mapping packed for the transfer kernel,
# the rig transfer with smoothing, the quality report, sequences. Kernels live in facexfer_core.
find_package(nlohmann_json 3 REQUIRED)
find_package(TinyGLTF REQUIRED)

file(GLOB FACEXFER_TRANSFER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(facexfer_transfer STATIC ${FACEXFER_TRANSFER_SOURCES})
target_link_libraries(facexfer_transfer
  PUBLIC facexfer_core facexfer_io facexfer_mapping
  PRIVATE nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF facexfer_warnings)
