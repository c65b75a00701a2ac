#!/usr/bin/env bash
# tests/alloc/reports_socket.sh HRCD HRCCTL HRC_ALLOC PLUGIN_DIR SOURCE_DIR WORK
# The allocation reports against a running daemon: hrcd runs the crusher cell (greedy) to
# its end; then `hrc-alloc why`, `summary` and `gantt --svg` are asked with only --socket
# (the daemon names its data_dir in daemon.status, asked through hrcctl) and must agree
# with the same commands given --data-dir. A socket with no daemon is exit 3. hrcctl has
# no allocation command any more (it links no plugin code).
set -euo pipefail
HRCD=$1 HRCCTL=$2 ALLOC=$3 PLUGINS=$4 SRC=$5 WORK=$6
export HRCCTL
fail() { echo "reports_socket: $*" >&2; [[ -f $WORK/hrcd.log ]] && tail -20 "$WORK/hrcd.log" >&2; exit 1; }
rm -rf "$WORK" && mkdir -p "$WORK"
cat >"$WORK/hrcd.yaml" <<YAML
data_dir: $WORK/data
socket: {path: $WORK/hrcd.sock}
plugin_dirs: [$PLUGINS]
log_level: warn
cell: $SRC/config/cells/crusher.yaml
YAML
"$HRCD" --config "$WORK/hrcd.yaml" >"$WORK/hrcd.log" 2>&1 &
PID=$!
trap 'kill -9 $PID 2>/dev/null || true' EXIT
S=(--socket "$WORK/hrcd.sock")
done=0
for _ in $(seq 1 600); do
  kill -0 $PID 2>/dev/null || fail "hrcd exited early"
  if "$HRCCTL" status "${S[@]}" --json 2>/dev/null | grep -q '"finished":true'; then done=1; break; fi
  sleep 0.1
done
[[ $done == 1 ]] || fail "the crusher run did not finish in 60 s"

why=$("$ALLOC" why T26 "${S[@]}") || fail "why T26 --socket failed"
[[ $why == "T26: started by the human at t = "* ]] || fail "why T26: $why"
[[ $why == *"capable:   [\"human\"]"* ]] || fail "T26 is human-only (screwdriver): $why"
[[ $why == "$("$ALLOC" why T26 --data-dir "$WORK/data")" ]] || fail "why differs by --socket/--data-dir"

sum=$("$ALLOC" allocation summary "${S[@]}") || fail "allocation summary --socket failed"
grep -q "tasks done: 28 of 28" <<<"$sum" || fail "summary: $sum"
grep -q "^makespan: " <<<"$sum" || fail "summary has no makespan: $sum"
[[ $sum == "$("$ALLOC" summary --data-dir "$WORK/data")" ]] || fail "summary differs"

"$ALLOC" gantt "${S[@]}" --svg "$WORK/gantt.svg" >/dev/null || fail "gantt --socket failed"
grep -q "<svg" "$WORK/gantt.svg" || fail "gantt.svg is not SVG"

# hrcctl itself has no allocation command: it links no plugin code (issue 10, item 6).
if "$HRCCTL" why T26 --data-dir "$WORK/data" >/dev/null 2>&1; then fail "hrcctl still has why"; fi
rc=0; "$ALLOC" why T26 --socket "$WORK/nobody.sock" 2>/dev/null || rc=$?
[[ $rc == 3 ]] || fail "why against no daemon: exit $rc, want 3"

kill -TERM $PID
rc=0; wait $PID || rc=$?
trap - EXIT
[[ $rc == 0 ]] || fail "hrcd exited with $rc on SIGTERM"
echo "reports_socket: ok"
