# rates_vs_vcpus.gp - the seed's Figures 4 and 5: events per second per
# processor of each component against the number of renderers. A scalable
# component is a flat line. Variables: db, out, name, exp, scene, size.
load "plots/common.gp"
comps = "clear_tile add_points project_points depth_test trace_rays display_tile"
sel(c) = q(sprintf("SELECT r.vcpus, c.events_per_s_per_proc FROM runs r JOIN components c ON c.run_id = r.id WHERE r.experiment = '%s' AND r.scene = '%s' AND r.width = %d AND r.scheduling = 'static' AND c.component = '%s' AND c.events > 0 ORDER BY r.vcpus", exp, scene, size, c))
set title sprintf("%s: components of the parallel render cache, %s %dx%d", exp, scene, size, size)
set xlabel "renderers (processors)"
set ylabel "events per second per processor"
set logscale y
plot for [c in comps] sel(c) using 1:2 with linespoints lw 2 title c
load "plots/finish.gp"
