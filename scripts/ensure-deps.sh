#!/bin/sh
# Installs the Debian packages listed in deps/debian-packages.txt that are missing.
# As root it runs apt-get; otherwise it prints the exact command and fails.
set -eu
here=$(dirname "$0")
list="$here/../deps/debian-packages.txt"
missing=""
for p in $(sed -e 's/#.*//' "$list"); do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing="$missing $p"
    fi
done
[ -z "$missing" ] && exit 0
echo "tyndall: missing Debian packages:$missing" >&2
if [ "$(id -u)" -ne 0 ]; then
    echo "tyndall: run as root:  apt-get update && apt-get install -y$missing" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -q || true
apt-get install -y -q --no-install-recommends $missing
