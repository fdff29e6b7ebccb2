# mark31.gp - a scaling plot's line at 31 renderers, the most the seed
# measured: to its right, every point is a prediction.
set arrow 31 from 31, graph 0 to 31, graph 1 nohead dt 3 lw 1 lc rgb "#808080" back
set label 31 "31: the seed's largest" at 31, graph 0.04 right offset -0.5, 0 font ",9" tc rgb "#606060"
