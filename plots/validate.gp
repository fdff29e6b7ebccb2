# validate.gp - the validation table drawn: each component's predicted
# events per second per processor (simulated on validate's fit) against
# the median of its native repetitions, with the spread (half the range
# over the repetitions) as horizontal error bars; one point per case and
# component, the calibration case hollow. On the diagonal the prediction is
# exact; the dotted lines are 20% off, the target. Variables: db, out, name.
load "plots/common.gp"
comps = "clear_tile add_points project_points depth_test trace_rays display_tile"
sel(c, kind) = q(sprintf("SELECT measured, predicted, measured_spread FROM validation WHERE component = '%s' AND kind = '%s'", c, kind))
set title "validate: the simulated host against the host measured (rcsim validate)"
set xlabel "measured (native, median of repetitions) events per second per processor"
set ylabel "predicted (simulated) events per second per processor"
set logscale xy
plot for [i=1:words(comps)] sel(word(comps, i), 'prediction') using 1:2:($1 - $3):($1 + $3) \
         with xerrorbars pt 7 ps 1.2 lc i title word(comps, i), \
     for [i=1:words(comps)] sel(word(comps, i), 'calibration') using 1:2 \
         with points pt 6 ps 2 lc i notitle, \
     x with lines lc rgb "gray" dt 2 title "prediction = measurement", \
     1.2 * x with lines lc rgb "gray" dt 3 title "20% off", \
     0.8 * x with lines lc rgb "gray" dt 3 notitle
load "plots/finish.gp"
