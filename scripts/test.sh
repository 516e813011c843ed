#!/usr/bin/env bash
# Runs every test of selfother. Installs what the full suite needs when it is missing:
#   Debian: liblcm-dev liblcm-bin libglib2.0-dev (LCM 1.3.1, lcm-gen, lcm-logger, lcm-logplayer),
#           libclang-dev clang (bindgen), pkg-config, libssl-dev (roslibrust links OpenSSL),
#           iproute2 (the multi-host tests: network namespaces, veth), tmux (the monitor on a
#           terminal),
#           ROS 1 (bookworm's ros_comm 1.15): ros-core (roscore, roslaunch), python3-rospy,
#           python3-rostopic, python3-rosbag and the std/sensor/trajectory message packages
#           (the stock clients the ROS bridge and the fake TIAGo are tested against),
#           slurmctld slurmd slurm-client munge (tests/experiment_shard.rs starts a single-node
#           Slurm of its own for the experiment's job array; about 15 s to install)
#   PyPI:   lcm==1.5.3 in target/pyenv (Python peer for the interop and event-log tests)
# Then: formatting, clippy with every feature and with none (the default build, which needs no
# system package), the tests that need the features off, and the whole suite with every
# feature on.
set -euo pipefail
cd "$(dirname "$0")/.."

# install_debs FLAGS PKG...: installs those of PKG that are missing.
install_debs() {
    local flags=$1
    shift
    local need=()
    for pkg in "$@"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need+=("$pkg")
    done
    [ ${#need[@]} -gt 0 ] || return 0
    echo "== installing Debian packages: ${need[*]}"
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    if [ -z "${APT_UPDATED:-}" ]; then
        $sudo apt-get update -qq
        APT_UPDATED=1
    fi
    # shellcheck disable=SC2086
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq $flags "${need[@]}" >/dev/null
}
install_debs "" liblcm-dev liblcm-bin libglib2.0-dev libclang-dev clang pkg-config libssl-dev iproute2 tmux
install_debs --no-install-recommends ros-core python3-rospy python3-rostopic python3-rosbag \
    python3-std-msgs python3-sensor-msgs python3-trajectory-msgs
install_debs --no-install-recommends slurmctld slurmd slurm-client munge

# A 640x480 frame over udpm needs a 4 MiB socket buffer (recv_buf_size=4194304 in the URLs);
# the kernel caps it at net.core.rmem_max.
if [ "$(cat /proc/sys/net/core/rmem_max 2>/dev/null || echo 0)" -lt 4194304 ] && [ "$(id -u)" -eq 0 ]; then
    echo "== raising net.core.rmem_max to 4194304 for the udpm tests"
    sysctl -q -w net.core.rmem_max=4194304 || echo "   (could not; large udpm messages may drop)"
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
echo "== cargo clippy (default features: no system package needed)"
cargo clippy --workspace --all-targets -- -D warnings
echo "== without the lcm and zenoh features: their URLs are refused with the rebuild sentence"
cargo test -p selfother-bus --lib
cargo test -p selfother --test launch
echo "== cargo test (all features)"
cargo test --workspace --all-features
