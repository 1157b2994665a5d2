#!/usr/bin/env bash
# Installs the built tree into a temporary prefix, then builds every example of examples/
# as a standalone CMake project with find_package(pcl_spnerf COMPONENTS ...) against that prefix,
# and runs each one that has a run line in its RUN file (or load_scene on the Replica sample).
# Then: the installed app runs from the prefix (RUNPATH), a consumer of the superpoints
# component alone builds, works and pulls in no VTK / RE2 / OpenBLAS (readelf -d, ldd), and an
# unknown component is refused with a clear message.
set -euo pipefail
: "${BIN:?}" "${SRC:?}" "${SHARED:?}"
BUILD=$(dirname "$BIN")
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spnerf_install.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cmake --install "$BUILD" --prefix "$WORK/prefix" > "$WORK/install.log"
test -f "$WORK/prefix/lib/cmake/pcl_spnerf/pcl_spnerfConfig.cmake" || { echo "FAIL: no package config installed"; exit 1; }
test -f "$WORK/prefix/include/pcl/spnerf/io/dataset.h" || { echo "FAIL: headers not installed"; exit 1; }
for dir in "$SRC"/examples/*/; do
  name=$(basename "$dir")
  [ -f "$dir/CMakeLists.txt" ] || continue
  echo "== example $name"
  # The examples get the tree's own compile flags: a sanitized library (asan preset) and an
  # unsanitized program disagree on Eigen's heap (Eigen stops trusting malloc's alignment under
  # ASan), which shows as a bad free.
  cmake -S "$dir" -B "$WORK/ex_$name" -DCMAKE_PREFIX_PATH="$WORK/prefix" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS="${EXAMPLE_CXX_FLAGS:-}" -DCMAKE_EXE_LINKER_FLAGS="${EXAMPLE_LINK_FLAGS:-}" > "$WORK/cfg_$name.log" \
    || { cat "$WORK/cfg_$name.log"; echo "FAIL: configure $name"; exit 1; }
  cmake --build "$WORK/ex_$name" -j 2 > "$WORK/build_$name.log" || { tail -50 "$WORK/build_$name.log"; echo "FAIL: build $name"; exit 1; }
  if [ -f "$dir/RUN" ]; then
    # RUN holds one command line; $EX is the build folder, $SHARED the shared data, $OUT a temp dir.
    EX="$WORK/ex_$name" OUT="$WORK/out_$name" SHARED="$SHARED" SRC="$SRC" bash -c "mkdir -p \"\$OUT\" && $(cat "$dir/RUN")" \
      || { echo "FAIL: run $name"; exit 1; }
  fi
done

# Installed apps find their libraries through RUNPATH $ORIGIN/../lib (not the build tree).
"$WORK/prefix/bin/pcl_spnerf_superpoints" --help > /dev/null || { echo "FAIL: installed pcl_spnerf_superpoints --help"; exit 1; }
PREFIX_LIB=$(realpath "$WORK/prefix/lib")
for lib in $(ldd "$WORK/prefix/bin/pcl_spnerf_superpoints" | awk '/libpcl_spnerf/ {print $3}'); do
  case "$(realpath "$lib")" in
    "$PREFIX_LIB"/*) ;;
    *) echo "FAIL: installed app resolves $lib outside the prefix"; exit 1 ;;
  esac
done
# (Captured first: with pipefail, `ldd | grep -q` fails when grep exits at its first match
# while ldd still writes, SIGPIPE; seen under load.)
LDD_APP=$(ldd "$WORK/prefix/bin/pcl_spnerf_superpoints")
grep -q 'libpcl_spnerf_superpoints' <<< "$LDD_APP" || { echo "FAIL: installed app does not load libpcl_spnerf_superpoints"; exit 1; }

# A PCL user who wants only SupervoxelGraphCut: find_package(pcl_spnerf COMPONENTS superpoints)
# defines pcl_spnerf::superpoints (and what it links), not the other modules, and the program
# pulls in no VTK, RE2 or OpenBLAS library.
C="$WORK/consumer"
mkdir -p "$C"
cat > "$C/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.16)
project(superpoints_only CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(pcl_spnerf REQUIRED COMPONENTS superpoints)
foreach(t clip viz pipeline field language)
  if(TARGET pcl_spnerf::${t})
    message(FATAL_ERROR "component superpoints also defined pcl_spnerf::${t}")
  endif()
endforeach()
if(VTK_FOUND OR TARGET PkgConfig::RE2 OR TARGET PkgConfig::OPENBLAS)
  message(FATAL_ERROR "component superpoints looked for VTK, RE2 or OpenBLAS")
endif()
add_executable(superpoints_only main.cpp)
target_link_libraries(superpoints_only PRIVATE pcl_spnerf::superpoints)
CMAKE
cat > "$C/main.cpp" <<'CPP'
// Two perpendicular planes (floor and wall, 2 cm grid): the graph cut must separate them.
#include <pcl/point_types.h>
#include <pcl/spnerf/supervoxel_graph_cut.h>
#include <cstdio>
int main ()
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud (new pcl::PointCloud<pcl::PointXYZ>);
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j) {
      cloud->push_back (pcl::PointXYZ (0.02f * i, 0.02f * j, 0.0f));            // floor z = 0
      cloud->push_back (pcl::PointXYZ (0.02f * i, 1.0f, 0.02f * (j + 1)));      // wall y = 1
    }
  pcl::spnerf::SupervoxelGraphCut<pcl::PointXYZ> sp;
  sp.setInputCloud (cloud);
  std::vector<pcl::PointIndices> segments;
  sp.segment (segments);
  const std::vector<int>& labels = sp.getLabels ();
  std::printf ("%zu points, %zu superpoints\n", cloud->size (), segments.size ());
  // floor point (index 0) and wall point (index 1) in different superpoints
  return (segments.size () >= 2 && labels[0] >= 0 && labels[1] >= 0 && labels[0] != labels[1]) ? 0 : 1;
}
CPP
cmake -S "$C" -B "$C/build" -DCMAKE_PREFIX_PATH="$WORK/prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS="${EXAMPLE_CXX_FLAGS:-}" -DCMAKE_EXE_LINKER_FLAGS="${EXAMPLE_LINK_FLAGS:-}" > "$WORK/cfg_consumer.log" \
  || { cat "$WORK/cfg_consumer.log"; echo "FAIL: configure superpoints-only consumer"; exit 1; }
cmake --build "$C/build" -j 2 > "$WORK/build_consumer.log" || { tail -50 "$WORK/build_consumer.log"; echo "FAIL: build superpoints-only consumer"; exit 1; }
"$C/build/superpoints_only" || { echo "FAIL: superpoints-only consumer did not separate floor and wall"; exit 1; }
NEEDED_SP=$(readelf -d "$C/build/superpoints_only")
grep -q 'NEEDED.*libpcl_spnerf_superpoints' <<< "$NEEDED_SP" || { echo "FAIL: consumer does not link libpcl_spnerf_superpoints"; exit 1; }
if readelf -d "$C/build/superpoints_only" | grep NEEDED | grep -E 'libvtk|libre2|libopenblas'; then
  echo "FAIL: consumer links VTK / RE2 / OpenBLAS directly"; exit 1
fi
if ldd "$C/build/superpoints_only" | grep -E 'libvtk|libre2|libopenblas|libpcl_spnerf_(clip|kernels|viz|field)'; then
  echo "FAIL: consumer pulls in VTK / RE2 / OpenBLAS / other modules"; exit 1
fi
echo "superpoints-only consumer: $(ldd "$C/build/superpoints_only" | wc -l) shared objects, no VTK / RE2 / OpenBLAS"

# An unknown component fails with a message naming it and the known ones.
mkdir -p "$WORK/badcomp"
printf 'cmake_minimum_required(VERSION 3.16)\nproject(badcomp CXX)\nfind_package(pcl_spnerf REQUIRED COMPONENTS superpoints nosuchmodule)\n' > "$WORK/badcomp/CMakeLists.txt"
if cmake -S "$WORK/badcomp" -B "$WORK/badcomp/build" -DCMAKE_PREFIX_PATH="$WORK/prefix" > "$WORK/cfg_badcomp.log" 2>&1; then
  echo "FAIL: an unknown component was accepted"; exit 1
fi
grep -q "no component 'nosuchmodule'" "$WORK/cfg_badcomp.log" || { cat "$WORK/cfg_badcomp.log"; echo "FAIL: no clear message for an unknown component"; exit 1; }

echo "OK: installed package found and every example built and ran"
