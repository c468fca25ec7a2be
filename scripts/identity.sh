#!/usr/bin/env bash
# Runs every command of rockdem on small inputs into OUT with the binary BIN, so that two builds
# can be compared file by file (scripts/identity_compare.py). Used to prove that a refactor
# changes no output: `scripts/identity.sh old-rockdem /tmp/a; scripts/identity.sh new-rockdem
# /tmp/b; scripts/identity_compare.py /tmp/a /tmp/b`.
set -euo pipefail
BIN=$(realpath "$1"); OUT=$2
cd "$(dirname "$0")/.."
rm -rf "$OUT"; mkdir -p "$OUT"
export NODEVICE_SELECT=1
q=--quiet
$BIN $q run scenes/heishan_ucs.ron --out "$OUT/heishan" --frames 5000
$BIN $q run scenes/layered_45.ron --out "$OUT/layered"
$BIN $q run scenes/heishan_brazilian.ron --out "$OUT/brazilian"
$BIN $q run scenes/heishan_biaxial.ron --out "$OUT/biaxial"
$BIN $q run tests/scenes/small_ucs.ron --out "$OUT/small" --no-render
$BIN $q render "$OUT/heishan" --color-by displacement --out "$OUT/render_displacement.png"
$BIN $q calibrate tests/scenes/small_ucs.ron --target ucs_mpa=60,young_gpa=9 --out "$OUT/calibrate" || true
$BIN $q sweep tests/scenes/tiny_sweep.ron --out "$OUT/sweep"
(cd "$OUT" && $BIN $q render sweep) # relative: the sheet's title names the folder
$BIN $q rev tests/scenes/tiny_rev.ron --out "$OUT/rev"
$BIN $q dfn scenes/heishan_dfn.ron --out "$OUT/dfn"
$BIN $q check scenes/heishan_ucs.ron > "$OUT/check.txt"
$BIN $q gap selftest --quick --out "$OUT/selftest"
