#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace clutterpick::core {

// SHA-256 (FIPS 180-4) as 64 lower-case hex digits: what `sha256sum` prints, so that a model
// file named by `clutterpick --version` can be checked with the system's own tool.
std::string Sha256Hex(std::string_view bytes);
// Of a file's bytes; throws InputError naming the file when it cannot be read.
std::string Sha256HexOfFile(const std::filesystem::path& path);

}  // namespace clutterpick::core
