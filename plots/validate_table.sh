#!/bin/sh
# validate_table.sh DB - the validate experiment as a table: for each case
# (renderers, tile size) and component, measured and predicted events per
# second per processor and the prediction's error. The case with 1
# renderer and 32x32 tiles is the calibration case (fitted, not predicted).
db=${1:-results/results.db}
latest="SELECT max(id) FROM runs WHERE experiment = 'validate' AND mode = '%s' GROUP BY vcpus, tile_size"
nat=$(printf "$latest" native)
sim=$(printf "$latest" simulated)
sqlite3 -column -header "$db" "
SELECT rn.vcpus AS renderers, rn.tile_size AS tile,
       CASE WHEN rn.vcpus = 1 AND rn.tile_size = 32 THEN 'calibration' ELSE 'predicted' END AS kind,
       n.component, printf('%.4g', n.events_per_s_per_proc) AS measured,
       printf('%.4g', s.events_per_s_per_proc) AS predicted,
       printf('%+.0f%%', 100.0 * (s.events_per_s_per_proc / n.events_per_s_per_proc - 1)) AS error
FROM runs rn JOIN runs rs ON rs.vcpus = rn.vcpus AND rs.tile_size = rn.tile_size
JOIN components n ON n.run_id = rn.id JOIN components s ON s.run_id = rs.id AND s.component = n.component
WHERE rn.id IN ($nat) AND rs.id IN ($sim) AND n.events > 0 AND s.events > 0
ORDER BY kind, rn.vcpus, rn.tile_size, n.component"
