# Real clients read what `facexfer convert` writes: the Khronos glTF validator, three.js's
# GLTFLoader (both under Node, pinned in package-lock.json, installed by
# `npm ci --prefix tests/clients`), and facexfer itself. The GLB is made once, by the fixture test
# clients.convert_ict; the others require it. Without Node or node_modules these tests FAIL with
# the set-up instruction.
set(ict ${FACEXFER_TEST_DATA_DIR}/ict-facekit)
set(glb ${CMAKE_CURRENT_BINARY_DIR}/ict.glb)
set(setup_hint "run: npm ci --prefix tests/clients (or bash scripts/setup.sh)")

add_test(NAME clients.convert_ict COMMAND facexfer convert ${ict} -o ${glb})
set_tests_properties(clients.convert_ict PROPERTIES FIXTURES_SETUP clients_ict_glb TIMEOUT 120)

# The expected morph target names, worked out here from the folder's file names independently of
# facexfer's own rule: every OBJ but the neutral and the identity modes, sorted.
file(GLOB ict_objs RELATIVE ${ict} ${ict}/*.obj)
set(ict_names)
foreach(f ${ict_objs})
  get_filename_component(stem ${f} NAME_WE)
  if(NOT stem STREQUAL "generic_neutral_mesh" AND NOT stem MATCHES "^identity[0-9]+$")
    list(APPEND ict_names ${stem})
  endif()
endforeach()
list(SORT ict_names)
list(LENGTH ict_names ict_count)
list(JOIN ict_names "," ict_names_csv)

# Materials: a mesh with two materials in three runs and PNG maps from its MTL library
# (tests/data/materials), and the Jeeliz fox given its JPEG colour map with --texture.
set(materials_glb ${CMAKE_CURRENT_BINARY_DIR}/two_materials.glb)
set(fox_glb ${CMAKE_CURRENT_BINARY_DIR}/fox_textured.gltf)
add_test(NAME clients.convert_materials
  COMMAND facexfer convert ${CMAKE_SOURCE_DIR}/tests/data/materials/two_materials.obj -o ${materials_glb})
add_test(NAME clients.convert_fox_textured
  COMMAND facexfer convert ${FACEXFER_TEST_DATA_DIR}/jeeliz-fox --texture ${FACEXFER_TEST_DATA_DIR}/jeeliz-fox/diffuse_fox.jpg
          -o ${fox_glb})
set_tests_properties(clients.convert_materials clients.convert_fox_textured PROPERTIES
  FIXTURES_SETUP clients_material_glbs TIMEOUT 120)

find_program(FACEXFER_NODE node)
if(FACEXFER_NODE)
  add_test(NAME clients.gltf_validator
    COMMAND ${FACEXFER_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/validate.mjs ${glb})
  add_test(NAME clients.three_morph_targets
    COMMAND ${FACEXFER_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/three_load.mjs ${glb}
            --expect-count ${ict_count} --expect-names ${ict_names_csv} --expect-moving)
  add_test(NAME clients.gltf_validator_materials
    COMMAND ${FACEXFER_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/validate.mjs ${materials_glb})
  add_test(NAME clients.gltf_validator_textured
    COMMAND ${FACEXFER_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/validate.mjs ${fox_glb})
  add_test(NAME clients.three_materials
    COMMAND ${FACEXFER_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/three_load.mjs ${materials_glb}
            --expect-materials skin,eyes --expect-textures 2)
  add_test(NAME clients.three_textured_morphs
    COMMAND ${FACEXFER_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/three_load.mjs ${fox_glb}
            --expect-count 11 --expect-materials diffuse_fox --expect-textures 1 --expect-moving)
  set_tests_properties(clients.gltf_validator_materials clients.gltf_validator_textured clients.three_materials
    clients.three_textured_morphs PROPERTIES FIXTURES_REQUIRED clients_material_glbs TIMEOUT 120)
else()
  foreach(t clients.gltf_validator clients.three_morph_targets clients.gltf_validator_materials
            clients.gltf_validator_textured clients.three_materials clients.three_textured_morphs)
    add_test(NAME ${t} COMMAND ${CMAKE_COMMAND}
      "-DMESSAGE=Node.js (node) was not found when configuring: install Node.js >= 18, then ${setup_hint}"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/missing_tool.cmake)
  endforeach()
endif()

# facexfer reads its own GLB back: one CTest test for the whole executable (not one per case as
# facexfer_add_test does) because it needs the fixture, which gtest_discover_tests cannot set.
add_executable(clients_readback_test readback_test.cpp)
target_link_libraries(clients_readback_test PRIVATE facexfer_io facexfer_testing GTest::gtest_main facexfer_warnings)
add_test(NAME clients.facexfer_readback COMMAND clients_readback_test)
set_tests_properties(clients.facexfer_readback PROPERTIES ENVIRONMENT "FACEXFER_CLIENT_GLB=${glb}" TIMEOUT 120)

set_tests_properties(clients.gltf_validator clients.three_morph_targets clients.facexfer_readback PROPERTIES
  FIXTURES_REQUIRED clients_ict_glb TIMEOUT 120)

# A skinned character (Lee Perry-Smith skinned to one joint, beside a body mesh; made by
# make_skinned_character, tests/common/skinned_character.h): `facexfer transfer` onto its head
# writes the file back whole (io::write_gltf_scene), which the validator and three.js then read:
# a SkinnedMesh with its skeleton and the morph targets, the head's own ("smirk", with its
# animation, padded for the new targets) first.
find_package(TinyGLTF REQUIRED)
add_executable(make_skinned_character make_skinned_character.cpp)
target_link_libraries(make_skinned_character PRIVATE facexfer_io facexfer_testing TinyGLTF::TinyGLTF facexfer_warnings)
set(skinned_in ${CMAKE_CURRENT_BINARY_DIR}/skinned_character.glb)
set(skinned_out ${CMAKE_CURRENT_BINARY_DIR}/skinned_character_morphs.glb)
set(skinned_shapes jawOpen,eyeBlink_L,mouthSmile_L)
add_test(NAME clients.make_skinned_character COMMAND make_skinned_character ${skinned_in} --own-morph)
set_tests_properties(clients.make_skinned_character PROPERTIES FIXTURES_SETUP clients_skinned_in TIMEOUT 120)
add_test(NAME clients.transfer_skinned_character
  COMMAND facexfer transfer --source ${ict} --target ${skinned_in} --target-meshes head
          --target-landmarks ${CMAKE_SOURCE_DIR}/tests/data/landmarks/lee-perry-smith.landmarks.json
          --shapes ${skinned_shapes} -o ${skinned_out})
set_tests_properties(clients.transfer_skinned_character PROPERTIES FIXTURES_REQUIRED clients_skinned_in
  FIXTURES_SETUP clients_skinned_out TIMEOUT 300
  PASS_REGULAR_EXPRESSION "kept the scene of .*: 1 mesh given the morph targets; nodes, skins \\(1\\).*1 animation channel of its own morph weights kept")
if(FACEXFER_NODE)
  add_test(NAME clients.gltf_validator_skinned COMMAND ${FACEXFER_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/validate.mjs ${skinned_out})
  add_test(NAME clients.three_skinned_morphs
    COMMAND ${FACEXFER_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/three_load.mjs ${skinned_out}
            --expect-count 4 --expect-names smirk,${skinned_shapes} --expect-moving --expect-skinned 1)
  set_tests_properties(clients.gltf_validator_skinned clients.three_skinned_morphs PROPERTIES
    FIXTURES_REQUIRED clients_skinned_out TIMEOUT 120)
else()
  foreach(t clients.gltf_validator_skinned clients.three_skinned_morphs)
    add_test(NAME ${t} COMMAND ${CMAKE_COMMAND}
      "-DMESSAGE=Node.js (node) was not found when configuring: install Node.js >= 18, then ${setup_hint}"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/missing_tool.cmake)
  endforeach()
endif()
