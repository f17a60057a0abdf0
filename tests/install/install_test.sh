#!/bin/sh
# Installs clutterpick to a prefix, moves the prefix, and checks from the new place that the
# program finds its model and scenes beside itself, runs the demo on one scene, and that a
# project of its own finds the package and links the library.
# Usage: install_test.sh BUILD_DIR WORK_DIR SOURCE_DIR
set -eu
build=$1 work=$2 source=$3
rm -rf "$work"
mkdir -p "$work"
cmake --install "$build" --prefix "$work/installed" > "$work/install.log"
mv "$work/installed" "$work/moved"
prefix=$(cd "$work/moved" && pwd -P)
unset CLUTTERPICK_DATA_DIR

"$prefix/bin/clutterpick" --version > "$work/version.txt"
grep -q "^data $prefix/share/clutterpick\$" "$work/version.txt" || {
  echo "the moved program does not read its own share/clutterpick:"; cat "$work/version.txt"
  exit 1
}

mkdir "$work/one-scene"
cp "$prefix/share/clutterpick/scenes/pattern04.json" "$work/one-scene/"
"$prefix/bin/clutterpick" demo --scenes "$work/one-scene" --sims 50 --quiet \
  --out "$work/demo" > "$work/demo.txt"
test -s "$work/demo/report.html"
grep -q "Table I: the ten patterns" "$work/demo.txt"

cmake -S "$source/tests/install/outside" -B "$work/outside" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" > "$work/outside-configure.log"
cmake --build "$work/outside" > "$work/outside-build.log"
"$work/outside/slide_once" "$prefix/share/clutterpick/scenes/pattern01.json"

# The installed Python package finds the moved data too (where the module was built).
if [ -d "$prefix/lib/python3/dist-packages/clutterpick" ]; then
  PYTHONPATH="$prefix/lib/python3/dist-packages" /usr/bin/python3 -c "
import clutterpick, sys
expected = '$prefix/share/clutterpick'
found = str(clutterpick.data_dir())
clutterpick.load_scene(expected + '/scenes/pattern01.json')
sys.exit(0 if found == expected else 'the installed package reads ' + found)
"
fi
