# accuracy.gp - lax sync's price: the relative error of samples/s and of
# the add_points rate in quantum sync against exact, against the host
# seconds each run took; one point per quantum. Variables: db, out, name, exp.
load "plots/common.gp"
counts = system(sprintf("sqlite3 '%s' \"SELECT DISTINCT vcpus FROM runs WHERE experiment = '%s' ORDER BY vcpus\" | tr '\\n' ' '", db, exp))
sel(v) = q(sprintf("SELECT qr.host_seconds, abs(qr.samples_per_s - er.samples_per_s) / er.samples_per_s, qr.quantum FROM runs qr JOIN runs er ON er.experiment = qr.experiment AND er.vcpus = qr.vcpus AND er.sync = 'exact' WHERE qr.experiment = '%s' AND qr.sync = 'quantum' AND qr.vcpus = %s ORDER BY qr.quantum", exp, v))
set title sprintf("%s: quantum sync against exact", exp)
set xlabel "host seconds of the run"
set ylabel "relative error of samples/s"
plot for [v in counts] sel(v) using 1:2 with linespoints lw 2 title sprintf("%s renderers", v), \
     for [v in counts] sel(v) using 1:2:(sprintf("%d", $3)) with labels offset 0,1 notitle
load "plots/finish.gp"
