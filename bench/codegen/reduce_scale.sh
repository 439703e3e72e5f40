#!/bin/sh
# Scale sweep of the balanced model reduction (docs/performance.md, "Balanced model reduction"):
# time per phase and peak memory of one contact case against n (Ritz route with errors, the
# dense route where it fits, and one complex sparse LU of s^2 M + s C + K = one ADI shift).
#
#   bench/codegen/reduce_scale.sh run BUILD_DIR OUT.json [FILTER]   run the benchmark (nice -n 5)
#   bench/codegen/reduce_scale.sh plot OUT_PREFIX IN.json...        table OUT_PREFIX.dat, plot OUT_PREFIX.png
#
# e.g. reduce_scale.sh run build sweep.json && reduce_scale.sh plot docs/reduction_scale sweep.json
# FILTER defaults to every scale benchmark; one size: 'BM_ReduceScaleRitz/100000/'.
# Needs python3 and gnuplot (gnuplot-nox, in bootstrap's packages).
set -eu
mode=${1:?run or plot}
shift
case $mode in
run)
  build=${1:?build directory}
  out=${2:?output json}
  filter=${3:-'BM_ReduceScale|BM_ComplexShiftedLU'}
  exec nice -n 5 "$build/bench/codegen/codegen_bench_reduce" --benchmark_filter="$filter" \
    --benchmark_counters_tabular=true --benchmark_out="$out" --benchmark_out_format=json
  ;;
plot)
  prefix=${1:?output prefix}
  shift
  python3 - "$prefix.dat" "$@" <<'PY'
import json, sys
out, files = sys.argv[1], sys.argv[2:]
rows = []
for f in files:
    for b in json.load(open(f))["benchmarks"]:
        name = b["name"].split("/")
        kind = name[0].replace("BM_", "")
        g = lambda k: b.get(k, float("nan"))
        if kind == "ReduceScaleRitz":
            robot = "bar" if name[3] == "1" else "pneunet"
            red = sum(g(k) for k in ("factor_s", "static_s", "modes_s", "balancing_s"))
            err = g("frequency_s") + g("time_domain_s")
        elif kind == "ReduceScaleDense":
            robot, red, err = "bar", g("real_time"), 0.0
        else:
            robot, red, err = "pneunet", g("lu_numeric_s"), 0.0
        rows.append((kind, robot, int(g("n")), g("real_time"), g("cpu_s"), red, err, g("modes"),
                     g("peak_MiB"), g("model_MiB"), g("modes_s"), g("frequency_s"), g("time_domain_s"),
                     g("lu_analyse_s"), g("lu_numeric_s"), g("freq_err"), g("time_err")))
rows.sort(key=lambda r: (r[0], r[2]))
with open(out, "w") as o:
    o.write("# kind robot n wall_s cpu_s reduction_s errors_s modes peak_MiB model_MiB modes_s "
            "frequency_s time_domain_s lu_analyse_s lu_numeric_s freq_err time_err\n")
    for kind in ("ReduceScaleRitz", "ReduceScaleDense", "ComplexShiftedLU"):
        for r in rows:
            if r[0] == kind:
                o.write(" ".join(str(x) for x in r) + "\n")
        o.write("\n\n")  # gnuplot data blocks: index 0 Ritz, 1 dense, 2 LU
PY
  gnuplot <<GP
set terminal pngcairo size 1200,500 noenhanced font ",10"
set output "$prefix.png"
set multiplot layout 1,2
set logscale xy
set grid
set key bottom right
set xrange [500:200000]
set xlabel "free dof n"
set ylabel "wall time (s)"
set title "Balanced reduction, one contact case (2-core machine, shared)"
plot "$prefix.dat" index 0 using 3:6 with linespoints title "Ritz: reduction", \
     "" index 0 using 3:7 with linespoints title "Ritz: a-posteriori errors", \
     "" index 1 using 3:4 with linespoints title "dense route", \
     "" index 2 using 3:15 with linespoints title "one complex LU of s^2M+sC+K (one ADI shift)"
set ylabel "peak resident memory (MiB)"
set title "Peak memory (process high-water mark)"
plot "$prefix.dat" index 0 using 3:9 with linespoints title "Ritz, with errors", \
     "" index 0 using 3:10 with linespoints title "mesh + FEM model alone", \
     "" index 2 using 3:9 with linespoints title "complex LU"
unset multiplot
GP
  echo "wrote $prefix.dat $prefix.png"
  ;;
*) echo "usage: $0 run BUILD OUT.json [FILTER] | plot OUT_PREFIX IN.json..." >&2; exit 2 ;;
esac
