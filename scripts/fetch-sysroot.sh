#!/usr/bin/env bash
# Builds a private Debian sysroot for cross-building (make cores-arm64, nodes-arm64, cores-armhf):
#   scripts/fetch-sysroot.sh <arm64|armhf> [sysroot dir]
#
# Downloads the Debian 12 packages of that architecture listed in scripts/apt-packages-arm64.txt
# (the same names serve armhf) with
# `apt-get download` (nothing is installed: several arm64 -dev packages are not co-installable with
# the amd64 ones the native build needs) and extracts them with `dpkg-deb -x` into
#   <repo>/.ws/sysroot-<arch>        (override with the second argument)
# then makes the tree usable from outside a chroot: Debian's update-alternatives links for BLAS and
# LAPACK, development links missing from the runtime packages, absolute symlinks and the absolute
# /usr paths that some CMake package files carry.
# Idempotent: does nothing when the sysroot was built from the same package list and script.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
list="$here/apt-packages-arm64.txt"
arch="${1:-}"
case "$arch" in
  arm64) triplet=aarch64-linux-gnu ;;
  armhf) triplet=arm-linux-gnueabihf ;;
  *) echo "usage: $0 <arm64|armhf> [sysroot dir]" >&2; exit 2 ;;
esac
sysroot="${2:-$root/.ws/sysroot-$arch}"
debs="$sysroot-debs"

fail() { echo "[sysroot-$arch] ERROR: $*" >&2; exit 1; }

[ -f "$list" ] || fail "package list $list not found"
stamp_want="$(cat "$list" "$0" | sha256sum | cut -d' ' -f1) $arch $sysroot"
if [ -f "$sysroot/.rattle-sysroot-stamp" ] && [ "$(cat "$sysroot/.rattle-sysroot-stamp")" = "$stamp_want" ]; then
  echo "[sysroot-$arch] $sysroot is up to date"
  exit 0
fi

command -v apt-get >/dev/null && command -v dpkg-deb >/dev/null ||
  fail "apt-get and dpkg-deb are needed (Debian 12 host)"
if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
# apt must see the package lists of $arch (this installs nothing of it): enable the architecture once.
# (Output captured first: with pipefail, grep -q closing the pipe early would look like "missing".)
foreign="$(dpkg --print-foreign-architectures)"
if ! grep -qx "$arch" <<< "$foreign"; then
  echo "[sysroot-$arch] enabling the $arch apt architecture (dpkg --add-architecture $arch; apt-get update)"
  $SUDO dpkg --add-architecture "$arch" || fail "dpkg --add-architecture $arch failed"
  $SUDO apt-get update -qq || fail "apt-get update failed after adding the $arch architecture"
fi

# "name" -> name:arm64, "name:all" -> name (architecture-independent package).
pkgs=()
while read -r p; do
  case "$p" in
    *:all) pkgs+=("${p%:all}") ;;
    *) pkgs+=("$p:$arch") ;;
  esac
done < <(sed -e 's/#.*//' "$list" | tr -s ' \t' '\n' | grep -v '^$')

# One apt-cache call for the whole list (one call per package takes minutes on a loaded machine).
known_pkgs() { apt-cache show --no-all-versions "$@" 2>/dev/null |
  awk '/^Package:/ {p=$2} /^Architecture:/ {print ($2 == "all") ? p : p ":" $2}' | sort -u; }
missing=()
mapfile -t missing < <(comm -23 <(printf '%s\n' "${pkgs[@]}" | sort -u) <(known_pkgs "${pkgs[@]}"))
if [ ${#missing[@]} -ne 0 ]; then
  # Architecture enabled earlier but the lists were never refreshed: refresh once and look again.
  $SUDO apt-get update -qq || true
  mapfile -t missing < <(comm -23 <(printf '%s\n' "${pkgs[@]}" | sort -u) <(known_pkgs "${pkgs[@]}"))
fi
if [ ${#missing[@]} -ne 0 ]; then
  fail "apt does not know these packages: ${missing[*]}
Refresh the package lists (sudo apt-get update) or fix $list."
fi

echo "[sysroot-$arch] downloading ${#pkgs[@]} packages into $debs"
mkdir -p "$debs"
rm -f "$debs"/*.deb
if ! (cd "$debs" && apt-get download -q "${pkgs[@]}" > "$debs/download.log" 2>&1); then
  tail -n 20 "$debs/download.log" >&2
  fail "apt-get download failed (log: $debs/download.log); check the network and apt sources"
fi

tmp="$sysroot.tmp"
rm -rf "$tmp"
mkdir -p "$tmp"
for d in "$debs"/*.deb; do
  dpkg-deb -x "$d" "$tmp" || fail "cannot extract $d"
done
libdir="$tmp/usr/lib/$triplet"

# Absolute symlinks would point into the host: make them relative inside the sysroot.
while IFS= read -r -d '' l; do
  target="$(readlink "$l")"
  ln -sfn "$(realpath -m --relative-to="$(dirname "$l")" "$tmp$target")" "$l"
done < <(find "$tmp" -type l -lname '/*' -print0)

# update-alternatives links (made by the packages' postinst scripts, which dpkg-deb -x skips).
for alt in blas lapack; do
  for f in "$libdir/$alt"/lib"$alt".so*; do
    [ -e "$f" ] || continue
    [ -e "$libdir/$(basename "$f")" ] || ln -s "$alt/$(basename "$f")" "$libdir/$(basename "$f")"
  done
done
# Development links that live in packages we do not need (gfortran-12 for libgfortran.so).
[ -e "$libdir/libgfortran.so" ] || ln -s libgfortran.so.5 "$libdir/libgfortran.so"

# CMake package files that name host paths (/usr/include, /usr/lib/<triplet>/libX.so): point them
# into the sysroot so that nothing of the host leaks into the arm64 link.
for f in "$tmp"/usr/share/ompl/cmake/omplConfig.cmake; do
  [ -f "$f" ] && sed -i -E "/OMPL_INCLUDE_DIRS|OMPL_LIBRARY_DIRS|foreach\(_(dir|lib)/ s#(^|[\"; (])/usr/(include|lib)#\1$sysroot/usr/\2#g" "$f"
done
while IFS= read -r -d '' f; do
  sed -i -E "/INTERFACE_LINK_LIBRARIES|IMPORTED_LINK_INTERFACE_LIBRARIES/ s#(^|[\"; ])/usr/lib/#\1$sysroot/usr/lib/#g" "$f"
done < <(find "$tmp" -name '*Targets*.cmake' -print0)

# catkin package files (ROS) look their libraries up in the absolute /usr/lib/<triplet> first and
# name include directories below /usr/include (xmlrpcpp, eigen3), which exist on the host too:
# point both into the sysroot. (A bare /usr/include is left out by the files themselves.)
while IFS= read -r -d '' f; do
  sed -i -E -e "s#foreach\(path /usr/lib/$triplet\)#foreach(path $sysroot/usr/lib/$triplet)#" \
    -e "/_include_dirs|INCLUDE_DIRS/ s#(^|[\"; ])/usr/include/#\1$sysroot/usr/include/#g" "$f"
done < <(find "$tmp/usr/lib/$triplet/cmake" "$tmp/usr/share" \( -name '*Config.cmake' -o -name '*-extras.cmake' \) -print0 2>/dev/null)

# Sanity: the libraries the cores link must be there.
for f in libyaml-cpp.so libompl.so libBulletCollision.so libSimTKsimbody.so libgtest.a liblapack.so.3 \
         libblas.so.3 libdmumps_seq.so libroscpp.so librosconsole.so libtf2_ros.so; do
  [ -e "$libdir/$f" ] || fail "$f missing from the extracted packages (check $list)"
done
[ -e "$tmp/usr/lib/libipopt.so" ] || fail "libipopt.so missing from the extracted packages"

rm -rf "$sysroot"
mv "$tmp" "$sysroot"
echo "$stamp_want" > "$sysroot/.rattle-sysroot-stamp"
echo "[sysroot-$arch] ready: $sysroot ($(du -sh "$sysroot" | cut -f1))"
