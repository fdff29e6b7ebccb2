# imbalance.gp - uneven work per tile: for each scheduler, the longest any
# tile waited between two visits, relative to the mean time between a
# tile's visits (1: every tile refreshed as often; the render cache keeps
# every renderer busy, so uneven work shows here and not as idle time),
# against renderers, first-touch placement. Variables: db, out, name, exp.
load "plots/common.gp"
sel(sched) = q(sprintf("SELECT r.vcpus, r.longest_tile_wait * (c.events / (r.width * r.height * 1.0)) / r.virtual_seconds FROM runs r JOIN components c ON c.run_id = r.id AND c.component = 'clear_tile' WHERE r.experiment = '%s' AND r.scheduling = '%s' AND r.placement = 'first_touch' AND r.mode = 'simulated' ORDER BY r.vcpus", exp, sched))
set title sprintf("%s: the longest tile wait, in mean times between a tile's visits", exp)
set ylabel "longest wait / mean wait"
set xlabel "renderers"
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.8 border -1
set yrange [1:*]
plot sel('static') using 2:xtic(1) title "static", \
     sel('dynamic') using 2 title "dynamic", \
     sel('locality') using 2 title "locality"
load "plots/finish.gp"
