# psnr_vs_time.gp - image error against virtual time, one line per
# renderer count: the picture converging after the camera stops, and
# degrading while it moves. Variables: db, out, name, exp, scene.
load "plots/common.gp"
counts = system(sprintf("sqlite3 '%s' \"SELECT DISTINCT vcpus FROM runs WHERE experiment = '%s' AND scene = '%s' AND scheduling = 'static' ORDER BY vcpus\" | tr '\\n' ' '", db, exp, scene))
sel(v) = q(sprintf("SELECT f.virtual_time, f.psnr FROM frames f JOIN runs r ON f.run_id = r.id WHERE r.experiment = '%s' AND r.scene = '%s' AND r.scheduling = 'static' AND r.vcpus = %s ORDER BY f.frame", exp, scene, v))
set title sprintf("%s: image error against time, %s", exp, scene)
set xlabel "virtual time (s)"
set ylabel "PSNR against the full ray-traced image (dB)"
plot for [v in counts] sel(v) using 1:2 with linespoints lw 2 title sprintf("%s renderers", v)
load "plots/finish.gp"
