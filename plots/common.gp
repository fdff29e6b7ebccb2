# common.gp - shared set-up of rcsim's figures: called with db (the results
# database), out (the folder) and name (the file name without extension).
# q(sql) is a gnuplot data source that runs sql through the sqlite3 shell.
q(sql) = sprintf("< sqlite3 -separator ' ' '%s' \"%s\"", db, sql)
set terminal pngcairo size 900,600 noenhanced font "Sans,11"
set output sprintf("%s/%s.png", out, name)
set grid
set key outside right top
set datafile missing "NaN"
