#!/usr/bin/env bash
# tests/plugins/skeleton_in_hrcd.sh HRCD HRCCTL PLUGIN_DIR SKELETON_BUILD_DIR SOURCE_DIR WORK
# The out-of-tree skeleton (built against the installed SDK by plugin_skeleton_installed_sdk)
# loaded by hrcd itself: hrcd starts on the table cell with the built-in plugins and the
# skeleton's directory, `hrcctl plugins` lists example.skeleton healthy with its action,
# and hrcd stops cleanly on SIGTERM.
set -euo pipefail
HRCD=$1 HRCCTL=$2 PLUGINS=$3 SKEL=$4 SRC=$5 WORK=$6
fail() { echo "skeleton_in_hrcd: $*" >&2; [[ -f $WORK/hrcd.log ]] && cat "$WORK/hrcd.log" >&2; exit 1; }
[[ -f $SKEL/skeleton.so ]] || fail "$SKEL/skeleton.so is missing (plugin_skeleton_installed_sdk builds it)"
rm -rf "$WORK" && mkdir -p "$WORK/plugins"
cp "$SKEL/skeleton.so" "$WORK/plugins/" && chmod 0755 "$WORK/plugins/skeleton.so"
cat >"$WORK/hrcd.yaml" <<YAML
data_dir: $WORK/data
socket: {path: $WORK/hrcd.sock}
plugin_dirs: [$PLUGINS, $WORK/plugins]
cell: $SRC/config/cells/table_script.yaml
YAML
"$HRCD" --config "$WORK/hrcd.yaml" >"$WORK/hrcd.log" 2>&1 &
PID=$!
trap 'kill -9 $PID 2>/dev/null || true' EXIT
out=
for _ in $(seq 1 100); do
  if out=$("$HRCCTL" plugins --socket "$WORK/hrcd.sock" 2>/dev/null); then break; fi
  kill -0 $PID 2>/dev/null || fail "hrcd exited before serving"
  sleep 0.1
done
[[ -n $out ]] || fail "no answer from hrcctl plugins"
# `hrcctl plugins`: "id  version  kind  health", then "  serves: <actions>" (docs/plugins.md).
line=$(grep -E '^example\.skeleton ' <<<"$out") || fail "example.skeleton not listed: $out"
serves=$(grep -A1 -E '^example\.skeleton ' <<<"$out" | tail -n 1)
[[ $line == *" ok" && $serves == *"serves: "*skeleton.echo* ]] ||
  fail "skeleton not healthy or no action: $line / $serves"
for id in hrc.speech.console sim.script; do
  grep -qE "^$id " <<<"$out" || fail "$id not listed: $out"
done
echo "hrcd loaded: $line"
kill -TERM $PID
rc=0; wait $PID || rc=$?
trap - EXIT
[[ $rc == 0 ]] || fail "hrcd exited with $rc on SIGTERM"
echo "skeleton_in_hrcd: ok"
