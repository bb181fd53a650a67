#!/usr/bin/env bash
# Build BTK's Python module from source and install it into the pyCGM2 virtualenv.
#
# Why: pyCGM2 4.2 reads C3D only through BTK. Its wheel embeds BTK's SWIG wrapper
# (pyCGM2/btk/__init__.py) but not the compiled _btk module (a Windows .pyd in the
# upstream repo), and PyPI has no Linux BTK for CPython 3.11 ("btk" 0.3 is a 2014
# sdist; "moveck-bridge-btk" ships win_amd64 wheels only). pyCGM2 falls back to a
# top-level `import btk` when its embedded one fails to import, which is what this
# build provides.
#
# Usage: build_btk.sh BTKCORE_SRC VENV
#   BTKCORE_SRC  a checkout of github.com/Biomechanical-ToolKit/BTKCore
#                (we used commit d4c03aa9, "Merge pull request #11")
#   VENV         the virtualenv (e.g. /work/venv-pycgm2), numpy already installed
# Needs: g++, cmake, swig (Debian: apt-get install cmake swig patchelf).
set -euo pipefail
SRC=$(readlink -f "$1"); VENV=$(readlink -f "$2")
PY="$VENV/bin/python"
BUILD=${BUILD:-/tmp/btk-build}
PYINC=$("$PY" -c "import sysconfig; print(sysconfig.get_paths()['include'])")
PYLIB=$("$PY" -c "import sysconfig, os; print(os.path.join(sysconfig.get_config_var('LIBDIR'), sysconfig.get_config_var('LDLIBRARY')))")
NPINC=$("$PY" -c "import numpy; print(numpy.get_include())")
NPVER=$("$PY" -c "import numpy; print(numpy.__version__)")
SITE=$("$PY" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")

mkdir -p "$BUILD" && cd "$BUILD"
# BTK's CMake/FindNumPy.cmake runs a Python 2 print statement; giving NUMPY_VERSION and
# NUMPY_INCLUDE_DIR on the command line bypasses it. -w silences old-C++ warnings.
cmake "$SRC" -DCMAKE_BUILD_TYPE=Release -DBTK_WRAP_PYTHON=ON -DBUILD_SHARED_LIBS=ON \
  -DPYTHON_EXECUTABLE="$PY" -DPYTHON_INCLUDE_DIR="$PYINC" -DPYTHON_LIBRARY="$PYLIB" \
  -DNUMPY_INCLUDE_DIR="$NPINC" -DNUMPY_VERSION="$NPVER" \
  -DCMAKE_CXX_FLAGS="-w -std=gnu++11"
make -j"${JOBS:-2}"

# Install the SWIG module and the three BTK libraries beside it, found through $ORIGIN.
cp bin/btk.py bin/_btk.so "$SITE/"
for l in Common IO BasicFilters; do
  cp -L "bin/libBTK$l.so.0.4dev" "$SITE/"
  patchelf --set-rpath '$ORIGIN' "$SITE/libBTK$l.so.0.4dev"
done
patchelf --set-rpath "\$ORIGIN:$(dirname "$PYLIB")" "$SITE/_btk.so"
"$PY" -c "import btk; print('btk OK:', btk.__file__)"
