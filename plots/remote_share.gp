# remote_share.gp - the share of L2 misses served by another node's memory,
# by placement, for static, dynamic and locality tile scheduling
# (migration off and on as separate bars). Variables: db, out, name, exp.
load "plots/common.gp"
sel(sched, mig) = q(sprintf("SELECT r.placement, 100.0 * m.remote_misses / (m.local_misses + m.remote_misses) FROM runs r JOIN run_memory m ON m.run_id = r.id WHERE r.experiment = '%s' AND r.scheduling = '%s' AND r.migration = '%s' AND r.mode = 'simulated' ORDER BY r.placement", exp, sched, mig))
set title sprintf("%s: remote share of misses", exp)
set ylabel "remote misses (% of L2 misses)"
set xlabel "page placement"
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.8 border -1
set yrange [0:*]
plot sel('static', 'off') using 2:xtic(1) title "static, migration off", \
     sel('dynamic', 'off') using 2 title "dynamic, migration off", \
     sel('locality', 'off') using 2 title "locality, migration off", \
     sel('static', 'on') using 2 title "static, migration on", \
     sel('dynamic', 'on') using 2 title "dynamic, migration on", \
     sel('locality', 'on') using 2 title "locality, migration on"
load "plots/finish.gp"
