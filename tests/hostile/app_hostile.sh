#!/usr/bin/env bash
# `vbd run` under hostile conditions: SIGINT / SIGTERM mid-run, an --out folder with an
# earlier run, an unwritable --summary-json, control characters in a scene, out-of-range
# values, a bad VBD_SIMD. Usage: app_hostile.sh VBD_EXE WORK_DIR
set -u
VBD=$1
WORK=$2
rm -rf "$WORK"
mkdir -p "$WORK"
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# No frame file is partial, and no temporary file is left.
check_frames() {
  local dir=$1
  if ls -a "$dir" | grep -q '\.tmp$'; then fail "$dir: temporary files left: $(ls -a "$dir")"; fi
  for f in "$dir"/frame_*.obj; do
    [ -e "$f" ] || continue
    [ "$(tail -c 1 "$f" | od -An -c | tr -d ' ')" = '\n' ] || fail "$f does not end with a newline"
    # Every face of a frame refers to vertices that exist (a cut file has too few).
    awk '/^v /{n++} /^f /{for(i=2;i<=NF;i++){split($i,a,"/"); if(a[1]>n){bad=1}}} END{exit bad}' "$f" ||
      fail "$f: a face refers to a missing vertex"
  done
}

# 1. Signals: stop after the current step, exit 128 + signal, summary "interrupted".
for sig in INT TERM; do
  out="$WORK/sig_$sig"
  "$VBD" run cloth_hang --frames 100000 --quiet --out "$out" --summary-json "$WORK/sig_$sig.json" \
    >"$WORK/sig_$sig.log" 2>&1 &
  pid=$!
  for _ in $(seq 1 200); do
    [ -e "$out/frame_0002.obj" ] && break
    sleep 0.05
  done
  kill -"$sig" "$pid"
  wait "$pid"
  rc=$?
  want=$([ "$sig" = INT ] && echo 130 || echo 143)
  [ "$rc" = "$want" ] || fail "SIG$sig: exit $rc, expected $want ($(cat "$WORK/sig_$sig.log"))"
  grep -q "interrupted by SIG$sig" "$WORK/sig_$sig.log" || fail "SIG$sig: no message"
  grep -q '"status": "interrupted"' "$WORK/sig_$sig.json" || fail "SIG$sig: summary not interrupted"
  check_frames "$out"
done

# 2. --out into a folder with an earlier run: refused; --overwrite removes the old frames.
out="$WORK/again"
"$VBD" run chain --frames 5 --quiet --out "$out" >/dev/null 2>&1 || fail "first run failed"
"$VBD" run chain --frames 2 --quiet --out "$out" >"$WORK/again.log" 2>&1
rc=$?
[ "$rc" = 1 ] || fail "--out with an earlier run: exit $rc"
grep -q "earlier run.*--overwrite" "$WORK/again.log" || fail "--out: no clear message: $(cat "$WORK/again.log")"
"$VBD" run chain --frames 2 --quiet --out "$out" --overwrite >/dev/null 2>&1 || fail "--overwrite failed"
[ -e "$out/frame_0001.obj" ] || fail "--overwrite: no frame_0001"
[ -e "$out/frame_0004.obj" ] && fail "--overwrite left a stale frame_0004"
check_frames "$out"

# 3. An unwritable --summary-json fails before the run.
"$VBD" run beam --frames 100000 --quiet --summary-json "$WORK/no/such/dir/s.json" >"$WORK/sum.log" 2>&1
rc=$?
[ "$rc" = 1 ] || fail "--summary-json into a missing folder: exit $rc"
grep -q "summary-json.*does not exist" "$WORK/sum.log" || fail "--summary-json: $(cat "$WORK/sum.log")"
grep -q "^steps:" "$WORK/sum.log" && fail "--summary-json: the run went ahead"

# 4. Control characters in a scene are echoed escaped.
printf '{"name": "\\u001b[2Jx", "objects": [{"shape": {"type": "tet_box", "cells": [1, 1, 1]}, "bad\\u001bkey": 1}]}' \
  >"$WORK/esc.json"
"$VBD" run "$WORK/esc.json" --frames 1 >"$WORK/esc.log" 2>&1
grep -q $'\x1b' "$WORK/esc.log" && fail "a raw ESC byte reached the terminal"
grep -q 'bad\\x1bkey' "$WORK/esc.log" || fail "escaped key missing: $(cat -v "$WORK/esc.log")"

# 5. Out-of-range values name the key or option.
printf '{"fps": 1e-300, "objects": [{"shape": {"type": "tet_box", "cells": [1, 1, 1]}}]}' >"$WORK/fps.json"
"$VBD" run "$WORK/fps.json" >"$WORK/fps.log" 2>&1
[ $? = 1 ] && grep -q "fps.json:1:9: fps: expected" "$WORK/fps.log" || fail "fps 1e-300: $(cat "$WORK/fps.log")"
"$VBD" run beam --fps 1e-300 >"$WORK/cli.log" 2>&1
[ $? = 2 ] && grep -q -- "--fps: expected" "$WORK/cli.log" || fail "--fps 1e-300: $(cat "$WORK/cli.log")"

# 6. A step whose residual does not fall is reported (a warning, a count, the summary field),
#    and the run still succeeds: a stiff clamped beam at 2 sweeps per step.
cat >"$WORK/stall.json" <<'JSON'
{"frames": 3, "fps": 60, "solver": {"iterations": 2},
 "objects": [{"shape": {"type": "tet_box", "cells": [8, 2, 2], "size": [0.8, 0.1, 0.1]},
              "material": {"youngs_modulus": 1e12, "poisson_ratio": 0.3, "density": 1000},
              "transform": {"translation": [0.4, 1.0, 0.0]},
              "pins": [{"box": {"min": [-0.001, -10, -10], "max": [0.001, 10, 10]}}]}]}
JSON
"$VBD" run "$WORK/stall.json" --quiet --summary-json "$WORK/stall_summary.json" >"$WORK/stall.log" 2>&1
rc=$?
[ "$rc" = 0 ] || fail "stalled run: exit $rc ($(cat "$WORK/stall.log"))"
grep -q "warning: step 1 (frame 1) stalled" "$WORK/stall.log" || fail "no stall warning: $(cat "$WORK/stall.log")"
grep -Eq '"stalled_steps": [1-9]' "$WORK/stall_summary.json" || fail "stalled_steps: $(cat "$WORK/stall_summary.json")"

# 7. A material more nearly incompressible than the sweeps resolve freezes while its residual
#    looks converged: each step is flagged (a warning, a count, the summary field); with enough
#    sweeps for its lambda/mu (10 x sweeps) it is not.
cat >"$WORK/incompressible.json" <<'JSON'
{"frames": 3, "fps": 60,
 "objects": [{"shape": {"type": "tet_box", "cells": [10, 2, 2], "size": [1.0, 0.1, 0.1]},
              "material": {"youngs_modulus": 1e7, "poisson_ratio": 0.4999999, "density": 1000},
              "transform": {"translation": [0.5, 1.0, 0.0]},
              "pins": [{"box": {"min": [-0.001, -10, -10], "max": [0.001, 10, 10]}}]}]}
JSON
"$VBD" run "$WORK/incompressible.json" --quiet --summary-json "$WORK/inc_summary.json" >"$WORK/inc.log" 2>&1
rc=$?
[ "$rc" = 0 ] || fail "incompressible run: exit $rc ($(cat "$WORK/inc.log"))"
grep -q "warning: step 1 (frame 1): the material is more nearly incompressible (lambda/mu = 5e+06) than 20 sweeps" "$WORK/inc.log" ||
  fail "no incompressibility warning: $(cat "$WORK/inc.log")"
grep -q '"near_incompressible_steps": 3' "$WORK/inc_summary.json" || fail "near_incompressible_steps: $(cat "$WORK/inc_summary.json")"
sed 's/0.4999999/0.49/' "$WORK/incompressible.json" >"$WORK/compressible.json"
"$VBD" run "$WORK/compressible.json" --quiet --summary-json "$WORK/comp_summary.json" >"$WORK/comp.log" 2>&1
grep -q "incompressible" "$WORK/comp.log" && fail "nu = 0.49 at 20 sweeps flagged: $(cat "$WORK/comp.log")"
grep -q '"near_incompressible_steps": 0' "$WORK/comp_summary.json" || fail "nu = 0.49: $(cat "$WORK/comp_summary.json")"

# 8. --coarse turns the two-level correction on (and says so); the run succeeds.
"$VBD" run beam --frames 3 --coarse --quiet >"$WORK/coarse.log" 2>&1 || fail "--coarse: $(cat "$WORK/coarse.log")"
grep -q "coarse correction" "$WORK/coarse.log" || fail "--coarse not reported: $(cat "$WORK/coarse.log")"

# 9. The summary JSON stays valid JSON with control characters in the scene's strings, and
#    gives them back: CMake's JSON parser reads it (no Python on a bare machine).
printf '{"name": "\\u001b[2Jx", "objects": [{"shape": {"type": "tet_box", "cells": [1, 1, 1]}}]}' \
  >"$WORK/esc_name.json"
"$VBD" run "$WORK/esc_name.json" --frames 1 --quiet --summary-json "$WORK/esc_summary.json" >"$WORK/esc2.log" 2>&1
rc=$?
[ "$rc" = 0 ] || fail "esc_name.json with --summary-json: exit $rc ($(cat "$WORK/esc2.log"))"
cat >"$WORK/read_json.cmake" <<'CMAKE'
file(READ "${FILE}" text)
string(JSON name ERROR_VARIABLE err GET "${text}" scene)
if(err)
  message(FATAL_ERROR "not valid JSON: ${err}")
endif()
string(ASCII 27 esc)
if(NOT name STREQUAL "${esc}[2Jx")
  message(FATAL_ERROR "scene name read back as '${name}'")
endif()
string(JSON steps GET "${text}" steps)
if(NOT steps EQUAL 1)
  message(FATAL_ERROR "steps = ${steps}, expected 1")
endif()
CMAKE
cmake -DFILE="$WORK/esc_summary.json" -P "$WORK/read_json.cmake" >"$WORK/json.log" 2>&1 ||
  fail "summary JSON: $(cat "$WORK/json.log")"

# 10. VBD_SIMD: a level that does not exist is refused by name; generic always runs, and the
#     summary says which instruction set the sweep took.
VBD_SIMD=avx9 "$VBD" run chain --frames 1 --quiet >"$WORK/simd.log" 2>&1
rc=$?
[ "$rc" = 1 ] || fail "VBD_SIMD=avx9: exit $rc ($(cat "$WORK/simd.log"))"
grep -q "VBD_SIMD=avx9: expected generic or avx2" "$WORK/simd.log" ||
  fail "VBD_SIMD=avx9: no clear message: $(cat "$WORK/simd.log")"
VBD_SIMD=generic "$VBD" run chain --frames 2 --quiet --summary-json "$WORK/simd.json" \
  >"$WORK/simd2.log" 2>&1 || fail "VBD_SIMD=generic: $(cat "$WORK/simd2.log")"
grep -q '"simd": "generic"' "$WORK/simd.json" || fail "VBD_SIMD=generic: summary: $(cat "$WORK/simd.json")"

[ "$fails" = 0 ] && echo "all app checks passed"
exit "$fails"
