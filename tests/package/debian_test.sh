#!/usr/bin/env bash
# debian_test.sh BUILD_DIR SOURCE_DIR GENERATOR PYTHON: CTest package:debian.
# Makes the Debian package with cpack (cmake/packaging.cmake), checks its control fields
# (the project's version; dependencies found by dpkg-shlibdeps), unpacks it with
# `dpkg-deb -x` into a scratch folder (no root, nothing installed into the system) and uses
# what it holds from there: `peptflow --version`, a find_package(peptflow) consumer built
# and run against it, and `import peptflow` of its Python module.
set -euo pipefail
build=$1 source=$2 generator=$3 python=${4:-}
version=$(sed -n 's/^CMAKE_PROJECT_VERSION:STATIC=//p' "$build/CMakeCache.txt")
work=$build/package_debian_test
rm -rf "$work"
mkdir -p "$work"
fail() { echo "package:debian: $*" >&2; exit 1; }
start=$SECONDS

cpack --config "$build/CPackConfig.cmake" -B "$work/cpack" > "$work/cpack.log" 2>&1 ||
  { cat "$work/cpack.log"; fail "cpack failed"; }
deb=$(ls "$work"/cpack/peptflow_"$version"_*.deb) || fail "cpack made no peptflow_${version}_*.deb"
echo "package:debian: $(basename "$deb"), $(du -k "$deb" | cut -f1) KiB, made in $((SECONDS - start)) s"

[ "$(dpkg-deb -f "$deb" Package)" = peptflow ] || fail "Package is not peptflow"
[ "$(dpkg-deb -f "$deb" Version)" = "$version" ] || fail "Version is $(dpkg-deb -f "$deb" Version), not $version"
depends=$(dpkg-deb -f "$deb" Depends)
echo "package:debian: Depends: $depends"
# dpkg-shlibdeps must have found the shared libraries the binaries link.
for lib in libhdf5 libfmt libboost-program-options libstdc++6 libc6; do
  case "$depends" in *"$lib"*) ;; *) fail "Depends lacks $lib: $depends" ;; esac
done
contents=$(dpkg-deb -c "$deb")
for f in ./usr/bin/peptflow ./usr/include/peptflow/io/reader.hpp ./usr/include/peptflow.h \
         ./usr/lib/cmake/peptflow/peptflowConfig.cmake ./usr/lib/libpeptflow_c.so; do
  grep -q " $f\( \|$\)" <<<"$contents" || fail "the package lacks $f"
done
if grep -q " \./usr/local/" <<<"$contents"; then fail "the package installs into /usr/local"; fi

root=$work/root
dpkg-deb -x "$deb" "$root"
got=$("$root/usr/bin/peptflow" --version)
[ "$got" = "peptflow $version" ] || fail "peptflow --version said '$got'"

# A user's project, found through the unpacked CMake package.
cmake -S "$source/tests/package/consumer" -B "$work/consumer" -G "$generator" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$root/usr" > "$work/consumer.log" 2>&1 &&
  cmake --build "$work/consumer" >> "$work/consumer.log" 2>&1 ||
  { cat "$work/consumer.log"; fail "the find_package(peptflow) consumer did not build"; }
grep -q "$root/usr/lib/cmake/peptflow" "$work/consumer/CMakeCache.txt" ||
  fail "the consumer found another peptflow than $root/usr"
out=$("$work/consumer/consumer" "$source/data-samples/birmingham/sample_2p_static.csv")
[ "$out" = "30026 712" ] || fail "the consumer printed '$out', expected '30026 712'"

if [ -n "$python" ]; then
  site=$root/usr/lib/python3/dist-packages
  [ -f "$site/peptflow/__init__.py" ] || fail "the package lacks the Python module under /usr/lib/python3/dist-packages"
  out=$(cd "$work" && PYTHONPATH=$site "$python" -c 'import peptflow, sys; t = peptflow.read_lors(sys.argv[1]); print(len(t), peptflow.__version__, peptflow.__file__)' \
    "$source/data-samples/birmingham/sample_2p_static.csv")
  [ "$out" = "30026 $version $site/peptflow/__init__.py" ] || fail "import peptflow from the package gave '$out'"
fi
echo "package:debian: the unpacked package ran peptflow $version, built a consumer and imported the module ($((SECONDS - start)) s)"
