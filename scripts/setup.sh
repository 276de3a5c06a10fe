#!/usr/bin/env bash
# Install what lift needs on a fresh Debian machine: Mesa's Vulkan drivers (the lavapipe software
# adapter) when no Vulkan ICD is present. Safe to run repeatedly.
set -euo pipefail
# Any ICD file in either directory (an empty /etc/vulkan/icd.d must not hide the other one).
have_icd() {
  for f in /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json; do
    [ -e "$f" ] && return 0
  done
  return 1
}
if ! have_icd; then
  echo "setup: no Vulkan driver found; installing mesa-vulkan-drivers" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq mesa-vulkan-drivers >/dev/null
fi
command -v cargo >/dev/null || { echo "setup: cargo not found (install Rust with rustup)" >&2; exit 1; }
