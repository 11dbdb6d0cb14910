# Creates or updates the station's virtual environment in .venv (sourced by ./start and ./run-tests).
#
# usage: . tools/setup-env.sh [runtime|test]
# Installs the Debian libraries the dependencies need when run as root (otherwise names them), then
# pip-installs the project into .venv; a second run with an unchanged pyproject.toml installs nothing.

armlab_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
armlab_extras="${1:-runtime}"
armlab_venv="$armlab_root/.venv"

armlab_say() { printf 'armlab setup: %s\n' "$*" >&2; }

armlab_missing_debs() {
  # Prints the Debian packages among "$@" that are not installed.
  command -v dpkg-query >/dev/null 2>&1 || return 0
  local pkg
  for pkg in "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || printf '%s ' "$pkg"
  done
}

armlab_system_packages() {
  # libusb for pyrealsense2; EGL/GL, fontconfig and a font for Qt; the xcb libraries for Qt on a desktop.
  local wanted="libusb-1.0-0 libegl1 libgl1 libfontconfig1 libdbus-1-3 libxkbcommon0 fonts-dejavu-core"
  if [ "$armlab_extras" = runtime ]; then
    wanted="$wanted libxcb-cursor0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1 libxcb-randr0 libxcb-render-util0"
    wanted="$wanted libxcb-shape0 libxcb-xinerama0 libxcb-xkb1 libxkbcommon-x11-0 libx11-xcb1"
  fi
  local missing
  # shellcheck disable=SC2086
  missing="$(armlab_missing_debs $wanted)"
  [ -z "$missing" ] && return 0
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    armlab_say "installing system packages: $missing"
    # shellcheck disable=SC2086
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing; } >/dev/null 2>&1 \
      || armlab_say "could not install $missing; install them with apt-get and run again"
  else
    armlab_say "missing system packages: $missing"
    armlab_say "install them with: sudo apt-get install $missing"
    armlab_say "(without libusb-1.0-0 only the RealSense camera is unavailable; simulation and tests still work)"
  fi
}

armlab_make_venv() {
  [ -x "$armlab_venv/bin/python" ] && return 0
  local py
  py="$(command -v python3.11 || command -v python3 || true)"
  if [ -z "$py" ] || ! "$py" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
    armlab_say "Python 3.11 or newer is needed (found: ${py:-none}); install python3 and run again"
    return 1
  fi
  if ! "$py" -m venv "$armlab_venv" >/dev/null 2>&1; then
    rm -rf "$armlab_venv"
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
      armlab_say "installing python3-venv"
      { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv; } >/dev/null 2>&1
      "$py" -m venv "$armlab_venv" || return 1
    else
      armlab_say "cannot create a virtual environment; install it with: sudo apt-get install python3-venv"
      return 1
    fi
  fi
}

armlab_install_project() {
  local spec="." stamp
  [ "$armlab_extras" = test ] && spec=".[test]"
  stamp="$armlab_extras $(sha256sum "$armlab_root/pyproject.toml" | cut -d' ' -f1)"
  if [ -f "$armlab_venv/.armlab-installed" ] && grep -qxF "$stamp" "$armlab_venv/.armlab-installed"; then
    return 0
  fi
  armlab_say "installing the station and its dependencies into .venv (first run takes a few minutes)"
  # ./start --from-launcher defines armlab_notify (tools/launcher-feedback.sh): show this on the desktop too.
  if declare -F armlab_notify >/dev/null; then
    armlab_notify info "Setting up: installing the station and its dependencies; the first start takes a few minutes"
  fi
  local log="$armlab_venv/setup.log"
  if ! { "$armlab_venv/bin/python" -m pip install --disable-pip-version-check --upgrade pip \
      && (cd "$armlab_root" && "$armlab_venv/bin/python" -m pip install --disable-pip-version-check -e "$spec"); } \
      >"$log" 2>&1; then
    tail -n 20 "$log" >&2
    armlab_say "pip could not install the station (full log: .venv/setup.log)"
    return 1
  fi
  echo "$stamp" >>"$armlab_venv/.armlab-installed"
}

armlab_system_packages
armlab_make_venv && armlab_install_project
