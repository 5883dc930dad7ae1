// io::check_can_write / check_can_write_folder (host/core/file_util.h): an output that cannot be
// written is found before a command works, not after.
#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>

#include "host/core/file_util.h"
#include "tests/common/test_data.h"

namespace facexfer {
namespace {

namespace fs = std::filesystem;

TEST(FileUtil, CheckCanWriteNamesWhyAndLeavesNothingBehind) {
  const fs::path dir = testing::temp_dir("check-can-write");
  EXPECT_TRUE(io::check_can_write(dir / "out.glb").ok());
  EXPECT_TRUE(fs::is_empty(dir));  // the probe file is gone
  std::ofstream(dir / "file.txt") << "x";
  const Status missing = io::check_can_write(dir / "nowhere" / "out.glb");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("the folder '" + (dir / "nowhere").string() + "' does not exist"), std::string::npos)
      << missing.message();
  const Status under_file = io::check_can_write(dir / "file.txt" / "out.glb");
  ASSERT_FALSE(under_file.ok());
  EXPECT_NE(under_file.message().find("is not a folder"), std::string::npos) << under_file.message();
  const Status folder = io::check_can_write(dir);
  ASSERT_FALSE(folder.ok());
  EXPECT_NE(folder.message().find("is a folder"), std::string::npos) << folder.message();
  // Folders: an existing one, one to make (under a folder that exists), not one under a file.
  EXPECT_TRUE(io::check_can_write_folder(dir).ok());
  EXPECT_TRUE(io::check_can_write_folder(dir / "new" / "deeper").ok());
  EXPECT_FALSE(fs::exists(dir / "new"));  // nothing made
  const Status is_file = io::check_can_write_folder(dir / "file.txt");
  ASSERT_FALSE(is_file.ok());
  EXPECT_NE(is_file.message().find("is a file, not a folder"), std::string::npos) << is_file.message();
  EXPECT_FALSE(io::check_can_write_folder(dir / "file.txt" / "sub").ok());
  if (::geteuid() != 0) {  // root writes anywhere
    fs::create_directories(dir / "locked");
    fs::permissions(dir / "locked", fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_FALSE(io::check_can_write(dir / "locked" / "out.glb").ok());
    fs::permissions(dir / "locked", fs::perms::owner_all);
  }
}

}  // namespace
}  // namespace facexfer
