#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace clutterpick::core {

// Writes a file so that a reader never sees half of it: `write` fills a temporary file beside
// `path`, which is then renamed into place. Throws core::InputError naming `path` when the
// file cannot be written; the temporary file is removed.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& temporary)>& write);
// A whole file's bytes; throws core::InputError naming `path` when it cannot be read.
std::string ReadFileBytes(const std::filesystem::path& path);
// The same for text.
void WriteTextAtomically(const std::filesystem::path& path, const std::string& text);

}  // namespace clutterpick::core
