# facexfer_render: the offscreen renderer (Vulkan graphics pipeline on the project's device) and
# image files for previews. Vulkan + Eigen (+ header-only stb) only.
#
# Graphics shaders: the top-level glob takes only shaders/*.comp, so this folder embeds its own
# with the same facexfer_embed_shaders (glslangValidator picks the stage from the extension).
# Names must differ without the extension: the embedded array is named by the file's stem.
file(GLOB FACEXFER_RENDER_SHADERS CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/shaders/render_*.vert ${CMAKE_SOURCE_DIR}/shaders/render_*.frag)
facexfer_embed_shaders(facexfer_render_shaders ${FACEXFER_RENDER_SHADERS})

file(GLOB FACEXFER_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(facexfer_render STATIC ${FACEXFER_RENDER_SOURCES})
target_link_libraries(facexfer_render
  PUBLIC facexfer_core
  PRIVATE facexfer_render_shaders facexfer_warnings)
