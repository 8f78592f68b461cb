#!/usr/bin/env bash
# test_converge.sh PTPB - `ptpb converge`: the CSV and plots are written, and the
# unbiased path tracer's MSE against a much better reference falls as 1/n (fitted
# log-log slope -1; the MSE itself is averaged over 2880 cells, so the fit is tight:
# [-1.25, -0.75] allows for the reference's own noise, 1/64 of the last estimate's).
. "$(dirname "$0")/lib.sh" test_converge "$@"
cat > "$tmp/s.json" <<'JSON'
{"media": [{"name": "m", "type": "homogeneous", "sigma_s": 0.6, "sigma_a": 0.05}],
 "primitives": [{"type": "point", "position": [0.5, 0.1, 1.5], "emission": 1, "medium": "m"}],
 "camera": {"resolution": [8, 6], "fov": 30, "medium": "m",
            "transform": {"position": [0, 0, 0], "look_at": [0, 0, 1], "up": [0, 1, 0]}},
 "integrator": {"type": "ptpt", "max_bounces": 1, "time_bandwidth": 0.3},
 "transient": {"t_min": 4, "t_max": 12, "bins": 20}}
JSON
out=$("$ptpb" converge "$tmp/s.json" --reference-spp 16384 --methods transient_path_tracer,ptpt \
      --iterations 64 -o "$tmp/c" 2>&1)
rc=$?
[ $rc -eq 0 ] && ok || bad "converge exit $rc: $out"
for f in c.csv c_iterations.png c_time.png c_reference/transient.npy; do
  [ -s "$tmp/$f" ] && ok || bad "missing $f"
done
rows=$(grep -c '^transient_path_tracer,' "$tmp/c.csv" 2>/dev/null)
[ "$rows" = 7 ] && ok || bad "expected 7 path tracer rows (1 .. 64), got $rows"
slope=$(echo "$out" | awk '/^transient_path_tracer:/{m=1} m && /fitted/{print $NF; exit}')
echo "path tracer slope: $slope"
awk -v s="$slope" 'BEGIN { exit !(s > -1.25 && s < -0.75) }' && ok || bad "path tracer slope $slope not near -1"
echo "$out" | grep -q "equal time" && ok || bad "no equal-time line"
# equal time: --time S stops every method at S seconds; the film at the timeout is the last point
out=$("$ptpb" converge "$tmp/s.json" --reference "$tmp/c_reference/transient.npy" --methods ptpt,transient_path_tracer \
      --time 0.5 -o "$tmp/t" 2>&1)
rc=$?
[ $rc -eq 0 ] && ok || bad "converge --time exit $rc: $out"
t_eq=$(echo "$out" | sed -n 's/^equal time (\([0-9.]*\) s).*/\1/p')
echo "equal time at $t_eq s"
awk -v t="$t_eq" 'BEGIN { exit !(t >= 0.45 && t < 3) }' && ok || bad "--time 0.5: equal time at '$t_eq' s"
"$ptpb" converge "$tmp/s.json" --reference "$tmp/c_reference/transient.npy" --time 0 >/dev/null 2>&1
[ $? -eq 2 ] && ok || bad "--time 0 must exit 2"
"$ptpb" converge "$tmp/s.json" --iterations 4 >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "missing reference must exit 2"
"$ptpb" converge "$tmp/s.json" --reference "$tmp/nope.npy" >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "missing reference file must exit 2"
finish
