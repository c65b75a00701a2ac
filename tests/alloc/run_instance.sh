#!/usr/bin/env bash
# tests/alloc/run_instance.sh HRC_ALLOC SOURCE_DIR WORK
# `hrc-alloc run` on a user's own instance file (docs/allocation.md, "Your own instance
# file"): on examples/allocation/shelf.yaml every policy's makespan and a Gantt lane per
# agent are printed, planned is no worse than greedy, the JSON agrees with the text; the
# same instance as JSON reads the same; a malformed file fails with exit 2 and an error
# naming the file, the line and the field.
set -euo pipefail
ALLOC=$1 SRC=$2 WORK=$3
fail() { echo "run_instance: $*" >&2; exit 1; }
rm -rf "$WORK" && mkdir -p "$WORK"
EX=$SRC/examples/allocation/shelf.yaml

out=$("$ALLOC" run "$EX" --svg "$WORK/shelf") || fail "run failed: $out"
for p in sequential greedy planned; do
  grep -Eq "^$p +[0-9]+\.[0-9]{3} " <<<"$out" || fail "no makespan line for $p: $out"
  grep -Eq "^$p: makespan [0-9]+\.[0-9]{3} s$" <<<"$out" || fail "no Gantt header for $p: $out"
  grep -q "<svg" "$WORK/shelf-$p.svg" || fail "shelf-$p.svg is not SVG"
done
grep -Eq "^  alice [a-z_|.-]+$" <<<"$out" || fail "no Gantt lane for alice: $out"
grep -Eq "^  ur5   [a-z_|.-]+$" <<<"$out" || fail "no Gantt lane for ur5: $out"
# screw_bar and back_panel are the worker's only (null duration, capable list).
grep -Eq "^    screw_bar +alice " <<<"$out" || fail "screw_bar not on alice: $out"
grep -q "^    screw_bar +ur5 " <<<"$out" && fail "screw_bar on ur5: $out"
grep -q "^    back_panel +ur5 " <<<"$out" && fail "back_panel on ur5: $out"

js=$("$ALLOC" run "$EX" --json) || fail "run --json failed"
python3 - "$js" "$out" <<'PY' || fail "the JSON and the text disagree"
import json, re, sys
j = json.loads(sys.argv[1]); text = sys.argv[2]
mk = {p["policy"]: p["makespan_s"] for p in j["policies"]}
assert set(mk) == {"sequential", "greedy", "planned"}, mk
assert mk["planned"] <= mk["greedy"] + 1e-9, mk
assert mk["greedy"] < mk["sequential"], mk
for p, v in mk.items():
    m = re.search(r"^%s +([0-9.]+) " % p, text, re.M)
    assert m and abs(float(m.group(1)) - v) < 1e-3, (p, v)
for p in j["policies"]:
    assert len(p["bars"]) == j["tasks"] == 8, p
PY

# The same instance as JSON (JSON is read as YAML).
python3 - "$EX" "$WORK/shelf.json" <<'PY'
import sys
try:
    import yaml
except ImportError:
    sys.exit(0)
json_text = __import__("json").dumps(yaml.safe_load(open(sys.argv[1])))
open(sys.argv[2], "w").write(json_text)
PY
if [[ -f $WORK/shelf.json ]]; then
  [[ "$("$ALLOC" run "$WORK/shelf.json" --json)" == "$js" ]] || fail "shelf.json differs from shelf.yaml"
fi

# Malformed files: exit 2, the error names the line and the field.
bad() {  # bad NAME EXPECTED-SUBSTRING  (file content on stdin)
  cat >"$WORK/$1"
  local rc=0 err
  err=$("$ALLOC" run "$WORK/$1" 2>&1 >/dev/null) || rc=$?
  [[ $rc == 2 ]] || fail "$1: exit $rc, want 2 ($err)"
  [[ $err == *"$2"* ]] || fail "$1: error does not name '$2': $err"
}
bad neg.yaml "neg.yaml:5:37: tasks[1] (b).duration.arm: expected a positive number" <<'Y'
agents: {bob: human, arm: robot}
tasks:
  - id: a
    duration: 3
  - {id: b, duration: {bob: 2, arm: -1}}
Y
bad after.yaml "after.yaml:5:21: tasks[1] (b).after: 'c' is not a task id" <<'Y'
agents: {bob: human}
tasks:
  - id: a
    duration: 3
  - {id: b, after: [c], duration: 2}
Y
bad key.yaml "key.yaml:4:5: tasks[0] (a).durations: unknown key" <<'Y'
agents: {bob: human}
tasks:
  - id: a
    durations: 3
Y
bad agent.yaml "agent.yaml:1:27: agents.arm: 'robto': expected human or robot" <<'Y'
agents: {bob: human, arm: robto}
tasks:
  - {id: a, duration: 3}
Y
bad nocap.yaml "nocap.yaml:3:5: tasks[0] (a): no capable agent" <<'Y'
agents: {bob: human, arm: robot}
tasks:
  - id: a
    duration: {bob: 3}
    capable: [arm]
Y
echo "run_instance: ok"
