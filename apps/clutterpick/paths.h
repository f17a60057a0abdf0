#pragma once

#include <filesystem>

namespace clutterpick::app {

// Where the shipped model and scenes are: $CLUTTERPICK_DATA_DIR when set, else found relative
// to the program itself (PREFIX/bin/clutterpick reads PREFIX/share/clutterpick; a build tree's
// program reads BUILD/share/clutterpick, which links back to the sources), so that an installed
// tree can be moved. Throws InputError when neither holds models/default.pt.
std::filesystem::path DataDirectory();

// The shipped network, DataDirectory()/models/default.pt.
std::filesystem::path DefaultModelPath();

}  // namespace clutterpick::app
