#!/usr/bin/env bash
# Runs every test of selfother. Installs what the full suite needs when it is missing:
#   Debian: liblcm-dev liblcm-bin libglib2.0-dev (LCM 1.3.1, lcm-gen, lcm-logger, lcm-logplayer),
#           libclang-dev clang (bindgen), pkg-config
#   PyPI:   lcm==1.5.3 in target/pyenv (Python peer for the interop and event-log tests)
# Then: formatting, clippy, the default (no system package) build, and the whole suite with
# every feature on.
set -euo pipefail
cd "$(dirname "$0")/.."

need_debs=()
for pkg in liblcm-dev liblcm-bin libglib2.0-dev libclang-dev clang pkg-config; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need_debs+=("$pkg")
done
if [ ${#need_debs[@]} -gt 0 ]; then
    echo "== installing Debian packages: ${need_debs[*]}"
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_debs[@]}" >/dev/null
fi

PYENV_DIR="$PWD/target/pyenv"
if ! "$PYENV_DIR/bin/python" -c 'import lcm' 2>/dev/null; then
    echo "== creating $PYENV_DIR with PyPI lcm"
    python3 -m venv "$PYENV_DIR"
    "$PYENV_DIR/bin/pip" install -q lcm==1.5.3
fi
export SELFOTHER_PYTHON="$PYENV_DIR/bin/python"

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy (all features)"
cargo clippy --workspace --all-targets --all-features -- -D warnings
echo "== cargo build (default features: no system package needed)"
cargo build --workspace --all-targets
echo "== without the lcm feature: LCM URLs are refused with the rebuild sentence"
cargo test -p selfother-bus --lib
cargo test -p selfother --test launch
echo "== cargo test (all features)"
cargo test --workspace --all-features
