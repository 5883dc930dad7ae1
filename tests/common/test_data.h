// Where the tests find the shared real meshes, and a cache of loaded ones so that a suite
// loads each mesh once (geometry-central's asset fixture).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace facexfer::testing {

// ../shared/data (or $FACEXFER_DATA).
std::filesystem::path data_dir();
// data_dir() / relative; the test fails (GTEST_SKIP is not used: missing data is a broken set-up).
std::filesystem::path data_path(const std::string& relative);
// The build folder (where the facexfer binary lives) and the source folder.
std::filesystem::path binary_dir();
std::filesystem::path source_dir();
// A fresh empty temporary folder for one test, removed at process exit.
std::filesystem::path temp_dir(const std::string& name);

// Every neutral mesh in the shared data, as paths relative to data_dir().
const std::vector<std::string>& shared_neutral_meshes();

}  // namespace facexfer::testing
