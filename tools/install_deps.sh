#!/usr/bin/env bash
# Installs every build and test dependency of Voxel-ESVIO from Debian 12 packages.
# Idempotent: when everything is present it only runs dpkg-query and the lounge scene's
# extraction check (under 1 s; the extraction itself, about 1 s more, only when it is stale).
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git
  clang libclang-rt-14-dev
  libeigen3-dev
  libabsl-dev
  libopencv-dev
  libosmesa6-dev
  libassimp-dev
  libhdf5-dev hdf5-tools
  hdf5-filter-plugin hdf5-filter-plugin-blosc-serial
  libyaml-cpp-dev
  liblz4-dev libzstd-dev libflatbuffers-dev flatbuffers-compiler libexpat1-dev
  librosbag-storage-dev python3-rosbag python3-h5py
  libcli11-dev
  nlohmann-json3-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
  sweethome3d-furniture
)
# sweethome3d-furniture: the third-party furniture (meshes with photographic textures) of the
# lounge scene, extracted into scenes/thirdparty/ below (scenes/README.md).

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
else
  echo "install_deps: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The lounge scene's models (about 1 s when the extraction is stale; git-ignored).
here="$(cd "$(dirname "$0")" && pwd)"
python3 "$here/thirdparty_scene/make_lounge.py" --if-stale
