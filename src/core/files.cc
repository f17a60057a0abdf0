#include "clutterpick/core/files.h"

#include <fstream>
#include <iterator>
#include <system_error>

#include "clutterpick/core/error.h"

namespace clutterpick::core {

namespace fs = std::filesystem;

void WriteFileAtomically(const fs::path& path,
                         const std::function<void(const fs::path& temporary)>& write) {
  const fs::path temporary = path.string() + ".tmp";
  try {
    write(temporary);
    fs::rename(temporary, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
}

void WriteTextAtomically(const fs::path& path, const std::string& text) {
  WriteFileAtomically(path, [&](const fs::path& temporary) {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path.string(), "", "cannot write the file");
    out << text;
    // What the stream buffers reaches the disk only at close: a full disk fails there.
    out.close();
    if (!out) throw InputError(path.string(), "", "write failed (is the disk full?)");
  });
}

std::string ReadFileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot be read");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace clutterpick::core
