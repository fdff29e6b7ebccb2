# validate.gp - predicted against measured: each component's events per
# second per processor in a simulated run of the host (host.ini) against
# the same run measured natively, one point per component and case; on
# the diagonal the prediction is exact. The latest run of each case and
# mode counts. Variables: db, out, name, exp.
load "plots/common.gp"
comps = "clear_tile add_points project_points depth_test trace_rays display_tile"
latest(mode) = sprintf("SELECT max(id) FROM runs WHERE experiment = '%s' AND mode = '%s' GROUP BY vcpus, tile_size", exp, mode)
sel(c) = q(sprintf("SELECT n.events_per_s_per_proc, s.events_per_s_per_proc FROM runs rn JOIN runs rs ON rs.vcpus = rn.vcpus AND rs.tile_size = rn.tile_size JOIN components n ON n.run_id = rn.id AND n.component = '%s' JOIN components s ON s.run_id = rs.id AND s.component = '%s' WHERE rn.id IN (%s) AND rs.id IN (%s) AND n.events > 0 AND s.events > 0", c, c, latest('native'), latest('simulated')))
set title sprintf("%s: simulated host against measured host", exp)
set xlabel "measured (--native) events per second per processor"
set ylabel "predicted (simulated) events per second per processor"
set logscale xy
plot for [c in comps] sel(c) using 1:2 with points pt 7 ps 1.5 title c, \
     x with lines lc rgb "gray" dt 2 title "prediction = measurement"
load "plots/finish.gp"
