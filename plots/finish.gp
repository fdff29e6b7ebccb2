# finish.gp - after the PNG, the same figure again as SVG.
set terminal svg size 900,600 noenhanced font "Sans,11"
set output sprintf("%s/%s.svg", out, name)
replot
set output
