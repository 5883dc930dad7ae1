// Whole-file reads and atomic writes shared by every writer (mesh, rig, landmark, mapping, PNG).
// In the core (plain POSIX, no third-party library) so that the renderer can use it too; the
// names stay in facexfer::io, where the file writers that use most of them live.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "host/core/status.h"

namespace facexfer::io {

// The bytes of `path`. Errors name the file and the reason (missing, a folder, unreadable).
Result<std::string> read_file(const std::filesystem::path& path);

// Writes `contents` to `path` atomically: to a temporary file in the same folder, flushed to disk,
// then renamed over `path`. On any failure `path` is untouched (an old file stays as it was) and
// the temporary file is removed, so a failed write never leaves a partial file behind.
Status write_file_atomically(const std::filesystem::path& path, std::string_view contents);

// The extension of `path` in lower case, with its dot (".glb"), or "" when it has none.
std::string lower_extension(const std::filesystem::path& path);

}  // namespace facexfer::io
