#!/usr/bin/env bash
# Prepare the GPU check for the device machine (which has no network and no Rust): build here,
# strip and gzip the binary into .gpu/ (ignored by git, carried by the device call), and fetch
# the Vulkan/EGL loader packages into .gl/ as the device README describes. Then, with the device
# tool: run(command="bash scripts/gpu_check.sh", carry=[".gpu", ".gl"], timeout_s=540).
set -euo pipefail
cd "$(dirname "$0")/.."
for d in .gpu .gl; do
  grep -qx "/$d/" .git/info/exclude 2>/dev/null || echo "/$d/" >> .git/info/exclude
done
# `cargo test` builds target/release/lift with the features the tests use (a bare `cargo build`
# would rebuild burn with another feature set).
cargo test --release --locked --no-run
mkdir -p .gpu
strip -o .gpu/lift target/release/lift
gzip -9 -f .gpu/lift
ls -la .gpu
if [ ! -e .gl/done ]; then
  mkdir -p .gl /tmp/amd64/partial
  o='-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 -oDir::State::Lists=/tmp/amd64'
  # shellcheck disable=SC2086
  apt-get $o update -qq
  # shellcheck disable=SC2086
  (cd .gl && apt-get $o download libvulkan1 libegl1 libglvnd0 libopengl0 libgl1 libglx0 libgles2)
  touch .gl/done
fi
du -sh .gpu .gl
