# The video stage's tests. OpenCV is needed here only to write the bad test videos.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc videoio)

facexfer_add_test(sfm_factorization_test SOURCES factorization_test.cpp LIBS facexfer_sfm)
facexfer_add_test(sfm_landmark_model_test SOURCES landmark_model_test.cpp LIBS facexfer_sfm facexfer_io)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/reconstruct_test.cpp)
facexfer_add_test(sfm_reconstruct_test SOURCES reconstruct_test.cpp LIBS facexfer_sfm facexfer_io facexfer_transfer ${OpenCV_LIBS})
target_include_directories(sfm_reconstruct_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# The CLI tests run the facexfer binary.
add_dependencies(sfm_reconstruct_test facexfer)
endif()

# The synthetic clip: rendered by host/render (Vulkan), reconstructed by the video stage.
facexfer_add_test(sfm_synthetic_video_test SOURCES synthetic_video_test.cpp
  LIBS facexfer_sfm facexfer_render facexfer_io ${OpenCV_LIBS})
target_include_directories(sfm_synthetic_video_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
