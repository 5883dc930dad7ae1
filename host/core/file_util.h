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

// Whether write_file_atomically could write `path` now: `path` is not a folder, and its folder
// exists, is a folder and takes a new file (tried: a temporary file made and removed there). For
// commands that work long before they write, so that a mistyped -o fails at once instead of after
// the work. Errors name the path and the reason.
Status check_can_write(const std::filesystem::path& path);
// The same for an output folder that the command makes (create_directories) or writes into: `dir`
// is a folder or does not exist yet, and its nearest existing ancestor is a folder that takes a
// new file.
Status check_can_write_folder(const std::filesystem::path& dir);

// The extension of `path` in lower case, with its dot (".glb"), or "" when it has none.
std::string lower_extension(const std::filesystem::path& path);

}  // namespace facexfer::io
