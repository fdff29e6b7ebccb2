# throughput_vs_vcpus.gp - the seed's Figures 7 and 8: new samples per
# second (left) and points reprojected per second (right) against
# processors, one line per value of a column (method or scheduling).
# Variables: db, out, name, exp, scene, col, vals.
load "plots/common.gp"
set terminal pngcairo size 1300,550 noenhanced font "Sans,11"
set output sprintf("%s/%s.png", out, name)
sel(v, y) = q(sprintf("SELECT vcpus, %s FROM runs WHERE experiment = '%s' AND scene = '%s' AND %s = '%s' AND %s > 0 ORDER BY vcpus", y, exp, scene, col, v, y))
set multiplot layout 1,2 title sprintf("%s: %s", exp, scene)
set xlabel "renderers (processors)"
set key top left
set ylabel "new samples per second"
plot for [v in vals] sel(v, "samples_per_s") using 1:2 with linespoints lw 2 title v
set ylabel "points reprojected per second"
plot for [v in vals] sel(v, "points_per_s") using 1:2 with linespoints lw 2 title v
unset multiplot
set terminal svg size 1300,550 noenhanced font "Sans,11"
set output sprintf("%s/%s.svg", out, name)
set multiplot layout 1,2 title sprintf("%s: %s", exp, scene)
set ylabel "new samples per second"
plot for [v in vals] sel(v, "samples_per_s") using 1:2 with linespoints lw 2 title v
set ylabel "points reprojected per second"
plot for [v in vals] sel(v, "points_per_s") using 1:2 with linespoints lw 2 title v
unset multiplot
set output
