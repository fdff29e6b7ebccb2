# tornado.gp - the sensitivity analysis (rcsim sensitivity): for one scene
# and renderer count, how far each machine value at the low (blue) and the
# high (red) end of its range moves four predictions, in percent of the
# base run's; the parameters that move them most on top.
# Variables: db, out, name, exp, scene, vcpus.
load "plots/common.gp"
# a metric of run r.id, as SQL
m_samples = "r.samples_per_s"
m_points = "r.points_per_s"
m_add = "(SELECT events_per_s_per_proc FROM components c WHERE c.run_id = r.id AND c.component = 'add_points')"
m_remote = "(SELECT 1.0 * remote_misses / (local_misses + remote_misses) FROM run_memory m WHERE m.run_id = r.id)"
eff(metric) = q(sprintf("WITH e AS (SELECT s.parameter AS p, s.level AS l, %s AS y FROM sensitivity s JOIN runs r ON r.id = s.run_id WHERE r.experiment = '%s' AND r.scene = '%s' AND r.vcpus = %d), t AS (SELECT b.p AS p, 100.0 * (lo.y / b.y - 1) AS dl, 100.0 * (hi.y / b.y - 1) AS dh FROM e b JOIN e lo ON lo.p = b.p AND lo.l = 'low' JOIN e hi ON hi.p = b.p AND hi.l = 'high' WHERE b.l = 'base' AND b.y > 0) SELECT row_number() OVER (ORDER BY max(abs(dl), abs(dh)), p), p, dl, dh FROM t UNION ALL SELECT 1, '(no_events)', 0, 0 WHERE NOT EXISTS (SELECT 1 FROM t) ORDER BY 1", metric, exp, scene, vcpus))
lo0(v) = v < 0 ? v : 0
hi0(v) = v > 0 ? v : 0
set style fill solid 0.8 noborder
set xlabel "change from the base run (%)"
set key inside bottom right
set ytics scale 0 font ",8"
set grid x
unset grid
set grid xtics
# the four panels: a metric as SQL, and its title
array metric[4] = [m_samples, m_points, m_add, m_remote]
array title[4] = ["new samples per second", "points reprojected per second", \
                  "add_points events/s per processor", "remote share of misses"]
do for [fmt in "png svg"] {
    if (fmt eq "png") { set terminal pngcairo size 1400,1000 noenhanced font "Sans,10" }
    else { set terminal svg size 1400,1000 noenhanced font "Sans,10" }
    set output sprintf("%s/%s.%s", out, name, fmt)
    set multiplot layout 2,2 title sprintf("sensitivity: %s, %d renderers (blue: the low end of each range, red: the high end)", scene, vcpus)
    do for [i=1:4] {
        set title title[i]
        plot eff(metric[i]) using (0):1:(lo0($3)):(hi0($3)):($1-0.4):($1):ytic(2) with boxxyerror lc rgb "#3060c0" title "low", \
             "" using (0):1:(lo0($4)):(hi0($4)):($1):($1+0.4) with boxxyerror lc rgb "#c03030" title "high"
    }
    unset multiplot
}
set output
