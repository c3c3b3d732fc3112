#!/usr/bin/env bash
# Writes the fixtures of tests/shipped_outputs.rs: for each line of
# tests/fixtures/shipped/commands.txt, what BINARY prints (exit code, stdout,
# stderr), with OUT a fresh directory and the masks the test applies.
#   tools/shipped_fixtures.sh target/release/hybrid-robot
set -euo pipefail
bin="$(realpath "${1:?usage: shipped_fixtures.sh BINARY}")"
cd "$(dirname "$0")/.."
dir=tests/fixtures/shipped
rm -f "$dir"/*.out
n=0
while IFS= read -r line; do
    [[ -z "$line" || "$line" == \#* ]] && continue
    n=$((n + 1))
    out="$(mktemp -d)"
    # shellcheck disable=SC2086
    set +e
    "$bin" ${line//OUT/$out} >"$out.stdout" 2>"$out.stderr"
    code=$?
    set -e
    {
        printf '$ hybrid-robot %s\nexit %s\n--- stdout\n' "$line" "$code"
        cat "$out.stdout"
        printf -- '--- stderr\n'
        cat "$out.stderr"
    } | sed -e "s#$out#OUT#g" \
            -e 's/^wall time .*/wall time (masked)/' \
            -e 's/, [0-9.]* s$/, (time masked)/' >"$(printf '%s/%02d.out' "$dir" "$n")"
    rm -rf "$out" "$out.stdout" "$out.stderr"
done <"$dir/commands.txt"
echo "wrote $n fixtures to $dir"
