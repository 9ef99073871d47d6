#!/usr/bin/python3
"""Our DBSCAN (planner/intent/dbscan, through tests/oracle/dbscan_peer) against scikit-learn's
DBSCAN (Debian python3-sklearn) on the same points of noisy depth frames of the shipped scenarios:
the same core points, the same clusters of them, every border point listed by the cluster
scikit-learn gives it to and only by clusters with a core point within eps (brute force), the
same noise. Usage: sklearn_dbscan.py DBSCAN_PEER [frames per scenario]."""
import json
import subprocess
import sys

import numpy as np
from sklearn.cluster import DBSCAN


def check(frame):
    name = frame["frame"]
    points = np.array(frame["points"], dtype=np.float64)
    eps, min_points = frame["eps"], frame["min_points"]
    ours_core = np.array(frame["core"], dtype=bool)
    ours_label = np.array(frame["label"])
    listed = {}
    for cluster, point in frame["border"]:
        listed.setdefault(point, set()).add(cluster)
    theirs = DBSCAN(eps=eps, min_samples=min_points, algorithm="kd_tree").fit(points)
    their_core = np.zeros(len(points), dtype=bool)
    their_core[theirs.core_sample_indices_] = True
    errors = []
    if not np.array_equal(ours_core, their_core):
        differ = np.flatnonzero(ours_core != their_core)
        errors.append(f"{len(differ)} points differ in being core, first {differ[:5].tolist()}")
    ours_of_theirs, theirs_of_ours = {}, {}
    for i in np.flatnonzero(their_core & ours_core):
        a, b = int(theirs.labels_[i]), int(ours_label[i])
        if ours_of_theirs.setdefault(a, b) != b or theirs_of_ours.setdefault(b, a) != a:
            errors.append(f"core point {i}: the clusters differ")
            break
    core_by_cluster = {}
    for i in np.flatnonzero(ours_core):
        core_by_cluster.setdefault(int(ours_label[i]), []).append(i)
    border = noise = 0
    for i in np.flatnonzero(~their_core):
        their = int(theirs.labels_[i])
        mine = listed.get(int(i), set())
        if their < 0:
            noise += 1
            if mine:
                errors.append(f"noise point {i} is listed by {sorted(mine)}")
            continue
        border += 1
        if ours_of_theirs.get(their) not in mine:
            errors.append(f"border point {i}: not listed by scikit-learn's cluster {their}")
        for c in mine:  # a core point of each listing cluster lies within eps (brute force)
            d = np.sqrt(((points[core_by_cluster[c]] - points[i]) ** 2).sum(axis=1)).min()
            if d > eps:
                errors.append(f"border point {i}: cluster {c}'s nearest core point is {d:.4f} away")
        if len(errors) > 10:
            break
    clusters = len(set(theirs.labels_[theirs.labels_ >= 0].tolist()))
    if clusters != len(core_by_cluster):
        errors.append(f"{len(core_by_cluster)} clusters, scikit-learn {clusters}")
    print(f"{name} (eps {eps}, min_points {min_points}): {len(points)} points, {clusters} clusters, {int(their_core.sum())} core, "
          f"{border} border, {noise} noise: {'agree' if not errors else 'DIFFER'}")
    for e in errors[:10]:
        print(f"  {e}")
    return not errors


def main():
    peer = sys.argv[1]
    frames = sys.argv[2] if len(sys.argv) > 2 else "2"
    out = subprocess.run([peer, frames], capture_output=True, text=True, timeout=300)
    if out.returncode != 0:
        print(f"{peer} failed ({out.returncode}): {out.stderr}")
        return 1
    lines = [line for line in out.stdout.splitlines() if line.strip()]
    if not lines:
        print(f"{peer} printed no frames")
        return 1
    ok = all([check(json.loads(line)) for line in lines])
    print(f"{len(lines)} frames: {'all agree' if ok else 'some differ'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
