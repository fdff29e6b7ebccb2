# movie_curve.gp - the PSNR curve under each frame of the movie: the
# whole run's curve, and a marker at the frame's time. One PNG a frame,
# curve_NNNN.png, width w pixels (the movie's), from frames.tsv (frame,
# virtual time, PSNR). Variables: dir, n (frames), w, h.
set terminal pngcairo size w,h noenhanced font "Sans,10"
set datafile commentschars "#"
set xlabel "virtual time (s)" offset 0,0.5
set ylabel "PSNR (dB)"
set grid
set key off
set lmargin 9
set bmargin 3
data = dir . "/frames.tsv"
do for [i = 0:n - 1] {
    set output sprintf("%s/curve_%04d.png", dir, i)
    plot data using 2:3 with lines lw 2 lc rgb "#3060a0", \
         data every ::i::i using 2:3 with points pt 7 ps 1.5 lc rgb "#c03020"
}
