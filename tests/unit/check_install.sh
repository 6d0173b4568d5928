#!/usr/bin/env bash
# The install (docs/install.md) works on its own: `cmake --install` into a fresh prefix puts the
# programs, the DEM bridge, the example YADE scripts, the cases and the docs there, and the
# installed cases run from an empty folder elsewhere, the coupled one with the installed bridge.
#
#   check_install.sh install BUILD_DIR PREFIX   # (re)install BUILD_DIR into PREFIX, check files
#   check_install.sh single PREFIX              # installed sph: cavity, a few steps
#   check_install.sh coupled PREFIX             # installed sphdem-coupler + YADE: cavity with
#                                               # beads, two intervals, the installed bridge
#   check_install.sh consumer PREFIX SRC BUILD  # a program in SRC built in BUILD against the
#                                               # installed CMake package, then run
set -euo pipefail
mode=$1
fail() { echo "check_install: $*" >&2; exit 1; }

case "$mode" in
  install)
    build=$2 prefix=$3
    rm -rf "$prefix"
    cmake --install "$build" --prefix "$prefix" > /dev/null
    for f in bin/sph bin/sphdem-coupler \
             share/sphdem/python/sphdem_bridge/__init__.py share/sphdem/python/sphdem_bridge/bridge.py \
             share/sphdem/examples/hertz_mindlin.py share/sphdem/examples/visco_elastic.py \
             share/sphdem/cases/cavity/cavity.toml share/sphdem/cases/cavity_beads/cavity_beads.toml \
             share/sphdem/cases/cavity_beads/cavity_beads_hm.py share/sphdem/cases/cavity_beads/cavity_beads_ve.py \
             share/sphdem/cases/cavity_beads/beads_common.py share/sphdem/cases/cavity/README.md \
             share/sphdem/docs/install.md share/sphdem/docs/output-format.md \
             share/sphdem/docs/figures/cavity_re100_40x40.png share/sphdem/README.md; do
      [ -e "$prefix/$f" ] || fail "$prefix/$f was not installed"
    done
    [ -x "$prefix/bin/sph" ] && [ -x "$prefix/bin/sphdem-coupler" ] || fail "programs not executable"
    if find "$prefix" -name __pycache__ | grep -q .; then fail "__pycache__ installed"; fi
    echo "installed into $prefix: $(find "$prefix" -type f | wc -l) files"
    ;;
  single|coupled)
    prefix=$(cd "$2" && pwd) share=$(cd "$2" && pwd)/share/sphdem
    work=$(mktemp -d)  # an empty folder: nothing of the source or build tree at hand
    trap 'rm -rf "$work"' EXIT
    cd "$work"
    if [ "$mode" = single ]; then
      "$prefix/bin/sph" run "$share/cases/cavity/cavity.toml" --end 0.01 --out out -j 1 -q
      [ -s out/cavity.xdmf ] && [ -s out/cavity_00000000.h5 ] || fail "no cavity output in $work/out"
      echo "installed sph ran cavity to t = 0.01 s: $(ls out | wc -l) files"
    else
      # The child Python reports where it imported sphdem_bridge from (PYTHONVERBOSE, in the log).
      PYTHONVERBOSE=1 "$prefix/bin/sphdem-coupler" run "$share/cases/cavity_beads/cavity_beads.toml" \
        --dem "$share/cases/cavity_beads/cavity_beads_ve.py" --end 0.005 --out out -j 1 -q
      for f in cavity_beads.xdmf beads.xdmf timeseries.csv; do
        [ -s "out/$f" ] || fail "no $f in $work/out"
      done
      grep -q "code object from $share/python/sphdem_bridge/__init__.py" out/dem_bridge.log ||
        fail "the DEM child did not import the installed bridge: $(grep -m1 'sphdem_bridge/__init__' out/dem_bridge.log)"
      echo "installed sphdem-coupler ran cavity_beads (visco-elastic) to t = 0.005 s with $share/python/sphdem_bridge"
    fi
    ;;
  consumer)
    prefix=$(cd "$2" && pwd) src=$3 bld=$4
    rm -rf "$bld"
    cmake -S "$src" -B "$bld" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release > "$bld.log" 2>&1 ||
      { cat "$bld.log" >&2; fail "find_package(sphdem) with CMAKE_PREFIX_PATH=$prefix failed (log above)"; }
    cmake --build "$bld" >> "$bld.log" 2>&1 ||
      { cat "$bld.log" >&2; fail "building $src against the installed package failed (log above)"; }
    "$bld/consumer" "$src/../common/cases/box_2d.toml" || fail "the consumer program built against $prefix failed"
    ;;
  *) fail "unknown mode '$mode'" ;;
esac
