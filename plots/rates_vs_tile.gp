# rates_vs_tile.gp - the seed's Figure 6: events per second per processor
# of each component against the tile size. Variables: db, out, name, exp.
load "plots/common.gp"
comps = "clear_tile add_points project_points depth_test trace_rays display_tile"
sel(c) = q(sprintf("SELECT r.tile_size, c.events_per_s_per_proc FROM runs r JOIN components c ON c.run_id = r.id WHERE r.experiment = '%s' AND c.component = '%s' AND c.events > 0 ORDER BY r.tile_size", exp, c))
set title sprintf("%s: components against tile size", exp)
set xlabel "tile size (pixels on a side)"
set ylabel "events per second per processor"
set logscale xy
plot for [c in comps] sel(c) using 1:2 with linespoints lw 2 title c
load "plots/finish.gp"
