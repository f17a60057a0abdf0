#include "clutterpick/core/files.h"

#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "clutterpick/core/error.h"

namespace clutterpick::core {
namespace {

TEST(FilesTest, AWriteThatFailsOnAFullDiskIsAnErrorAndLeavesNoFile) {
  // The temporary file is /dev/full, which takes an open and refuses every byte (ENOSPC): what
  // a full disk does, found only when the stream's buffer is written out.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("clutterpick_full_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "scene.json";
  std::filesystem::create_symlink("/dev/full", dir / "scene.json.tmp");
  try {
    WriteTextAtomically(file, "{\"format\": \"clutterpick.scene/1\"}\n");
    ADD_FAILURE() << "the write succeeded";
  } catch (const InputError& error) {
    EXPECT_NE(error.problem().find("write failed"), std::string::npos) << error.what();
  }
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(file)));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace clutterpick::core
