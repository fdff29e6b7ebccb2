# band.gp - the sensitivity experiment's predictions against renderers,
# each with its band: the base run, and the lowest and highest value any
# one machine value at either end of its range gives (rcsim sensitivity).
# Dashed: ideal linear scaling from the fewest renderers.
# Variables: db, out, name, exp, scene.
load "plots/common.gp"
band(y) = q(sprintf("WITH p AS (SELECT r.vcpus AS n, max(CASE WHEN s.level = 'base' THEN r.%s END) AS b, min(r.%s) AS lo, max(r.%s) AS hi FROM sensitivity s JOIN runs r ON r.id = s.run_id WHERE s.level <> 'probe' AND r.experiment = '%s' AND r.scene = '%s' GROUP BY r.vcpus) SELECT n, b, lo, hi, (SELECT b * 1.0 / n FROM p ORDER BY n LIMIT 1) * n FROM p ORDER BY n", y, y, y, exp, scene))
set xlabel "renderers (processors)"
set key inside top left
load "plots/mark31.gp"
set xrange [0:*]
set yrange [0:*]
do for [fmt in "png svg"] {
    if (fmt eq "png") { set terminal pngcairo size 1300,550 noenhanced font "Sans,11" }
    else { set terminal svg size 1300,550 noenhanced font "Sans,11" }
    set output sprintf("%s/%s.%s", out, name, fmt)
    set multiplot layout 1,2 title sprintf("%s: %s, the base prediction and its band over the machine file's ranges", exp, scene)
    set ylabel "new samples per second"
    plot band("samples_per_s") using 1:2:3:4 with yerrorlines lw 2 title "base (bars: min to max over the ranges)", \
         "" using 1:5 with lines dt 2 lc 1 title "ideal linear"
    set ylabel "points reprojected per second"
    plot band("points_per_s") using 1:2:3:4 with yerrorlines lw 2 title "base (bars: min to max over the ranges)", \
         "" using 1:5 with lines dt 2 lc 1 title "ideal linear"
    unset multiplot
}
set output
