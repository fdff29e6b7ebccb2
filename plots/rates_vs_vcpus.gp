# rates_vs_vcpus.gp - the seed's Figures 4 and 5: events per second per
# processor of each component against the number of renderers. A scalable
# component is a flat line; the dashed lines are ideal scaling from the
# fewest renderers. Variables: db, out, name, exp, scene, size.
load "plots/common.gp"
comps = "clear_tile add_points project_points depth_test trace_rays display_tile"
# each component's rate, and (third column) ideal scaling from its run
# with the fewest renderers: for a rate per processor, that rate, flat
sel(c) = q(sprintf("WITH p AS (SELECT r.vcpus AS v, c.events_per_s_per_proc AS y FROM runs r JOIN components c ON c.run_id = r.id WHERE r.experiment = '%s' AND r.scene = '%s' AND r.width = %d AND r.scheduling = 'static' AND c.component = '%s' AND c.events > 0) SELECT v, y, (SELECT y FROM p ORDER BY v LIMIT 1) FROM p ORDER BY v", exp, scene, size, c))
set title sprintf("%s: components of the parallel render cache, %s %dx%d", exp, scene, size, size)
set xlabel "renderers (processors)"
set ylabel "events per second per processor"
set logscale y
load "plots/mark31.gp"
plot for [i=1:words(comps)] sel(word(comps, i)) using 1:2 with linespoints lw 2 lc i title word(comps, i), \
     for [i=1:words(comps)] sel(word(comps, i)) using 1:3 with lines dt 2 lc i notitle
load "plots/finish.gp"
