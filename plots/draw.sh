#!/bin/sh
# draw.sh DB OUT - draws every figure whose experiment is in the database.
# Each figure is one gnuplot script; this only picks its variables.
db=${1:-results/results.db}
out=${2:-plots/out}
if [ ! -f "$db" ]; then echo "plots: no results database at $db" >&2; exit 2; fi
mkdir -p "$out"
has() { [ "$(sqlite3 "$db" "SELECT count(*) FROM runs WHERE $1")" -gt 0 ]; }
draw() { # script name variables...
    script=$1; name=$2; shift 2
    if gnuplot -e "db='$db'; out='$out'; name='$name'; $*" "plots/$script.gp" 2>"$out/$name.log"; then
        echo "plots: $out/$name.png"
        rm -f "$out/$name.log"
    else
        echo "plots: $name: gnuplot failed (no data for it?), see $out/$name.log" >&2
        status=1
    fi
}
status=0
for exp in quickstart fig4 fig5 scale64 scale512; do
    for scene in teapot room; do
        for size in $(sqlite3 "$db" "SELECT DISTINCT width FROM runs WHERE experiment='$exp' AND scene='$scene' AND width = height"); do
            draw rates_vs_vcpus "${exp}_${scene}_${size}_components" \
                "exp='$exp'; scene='$scene'; size=$size"
        done
    done
done
for exp in fig7 fig8 scale64; do
    for scene in teapot room; do
        has "experiment='$exp' AND scene='$scene'" || continue
        draw throughput_vs_vcpus "${exp}_${scene}_throughput" \
            "exp='$exp'; scene='$scene'; col='method'; vals='serial_rc parallel_rc rtrt frameless'"
    done
done
# the two predictions on one figure: scale64 (to 63 renderers) and
# scale512 (to 511), a line for each experiment and image size
if has "experiment='scale512'"; then
    for scene in teapot room; do
        vals=$(sqlite3 "$db" "SELECT DISTINCT experiment || ':' || width FROM runs WHERE experiment IN ('scale64', 'scale512') AND scene = '$scene' ORDER BY experiment, width" | tr '\n' ' ')
        [ -n "$vals" ] || continue
        draw throughput_vs_vcpus "scaling_${scene}_throughput" \
            "exp='scale64 and scale512'; exps=\"'scale64', 'scale512'\"; scene='$scene'; col=\"experiment || ':' || width\"; vals='$vals'"
    done
fi
if has "experiment='quickstart'"; then
    draw throughput_vs_vcpus quickstart_teapot_scheduling \
        "exp='quickstart'; scene='teapot'; col='scheduling'; vals='static dynamic'"
    draw psnr_vs_time quickstart_teapot_psnr "exp='quickstart'; scene='teapot'"
fi
if has "experiment='fig6'"; then draw rates_vs_tile fig6_tiles "exp='fig6'"; fi
if has "experiment='accuracy' AND sync='quantum'"; then draw accuracy accuracy "exp='accuracy'"; fi
if [ "$(sqlite3 "$db" "SELECT count(*) FROM sqlite_master WHERE name = 'validation'")" = 1 ]; then
    draw validate validate ""
fi
if has "experiment='sched'"; then draw remote_share sched_remote_share "exp='sched'"; fi
if has "experiment='imbalance'"; then draw imbalance imbalance_tile_wait "exp='imbalance'"; fi
if [ "$(sqlite3 "$db" "SELECT count(*) FROM sqlite_master WHERE name = 'sensitivity'")" = 1 ]; then
    for pair in $(sqlite3 "$db" "SELECT DISTINCT r.experiment || ':' || r.scene || ':' || r.vcpus FROM sensitivity s JOIN runs r ON r.id = s.run_id"); do
        exp=${pair%%:*}; rest=${pair#*:}; scene=${rest%%:*}; vcpus=${rest#*:}
        draw tornado "${exp}_${scene}_${vcpus}_tornado" "exp='$exp'; scene='$scene'; vcpus=$vcpus"
    done
    for pair in $(sqlite3 "$db" "SELECT DISTINCT r.experiment || ':' || r.scene FROM sensitivity s JOIN runs r ON r.id = s.run_id"); do
        exp=${pair%%:*}; scene=${pair#*:}
        draw band "${exp}_${scene}_band" "exp='$exp'; scene='$scene'"
    done
fi
exit $status
