#!/bin/sh
# The command line: help, version, errors with status 2, and the tables demo.
set -u
bin=$1
out=$2
fails=0
passes=0
check() { # name, expected status, command...
    name=$1; want=$2; shift 2
    "$@" >"$out/stdout" 2>"$out/stderr"
    got=$?
    if [ "$got" -ne "$want" ]; then
        echo "FAIL: $name: exit $got, expected $want"; cat "$out/stderr"; fails=$((fails + 1))
    else
        passes=$((passes + 1))
    fi
}
expect_text() { # name, file, text
    if grep -q -- "$3" "$2"; then passes=$((passes + 1)); else echo "FAIL: $1: '$3' not in $2:"; cat "$2"; fails=$((fails + 1)); fi
}
mkdir -p "$out"
check "help" 0 "$bin" --help
expect_text "help lists tables" "$out/stdout" "tables"
check "version" 0 "$bin" --version
expect_text "version" "$out/stdout" "tyndall 0.1.0"
check "no command" 2 "$bin"
check "unknown command" 2 "$bin" frobnicate
expect_text "unknown command named" "$out/stderr" "unknown command 'frobnicate'"
check "tables help" 0 "$bin" tables --help
expect_text "tables help" "$out/stdout" "usage: tyndall tables"
check "tables bad g" 2 "$bin" tables --g 1.5 -o "$out/t"
expect_text "bad g named" "$out/stderr" "phase.g"
check "tables g not a number" 2 "$bin" tables --g abc
expect_text "g not a number" "$out/stderr" "--g: expected a finite number"
check "tables unknown phase" 2 "$bin" tables --phase fuzzy
expect_text "unknown phase" "$out/stderr" "fuzzy"
check "tables unknown option" 2 "$bin" tables --bogus
check "tables run" 0 "$bin" tables -o "$out/t" --rays 2000 --surface-points 2
expect_text "tables size" "$out/stdout" "gamma tables"
expect_text "tables error" "$out/stdout" "L_dss error"
for f in gamma.png surface.png; do
    if [ -s "$out/t/$f" ]; then passes=$((passes + 1)); else echo "FAIL: $out/t/$f missing"; fails=$((fails + 1)); fi
done
echo "cli: $passes passed, $fails failed"
[ "$fails" -eq 0 ]
