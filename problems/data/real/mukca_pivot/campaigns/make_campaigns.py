"""Derive the campaign files of this folder from mukca_pivot.csv (run from the repository root:
python problems/data/real/mukca_pivot/campaigns/make_campaigns.py). One campaign per robot and
tool placement: a pivot block per socket (the joint rows of raw/<robot>/<placement>/hole_<k>.csv,
with a q1..q7 header) and the known 50 mm socket distance; and one per robot and pair of
placements (<robot>_without_<placement>.yaml: the two other placements, their four sockets and
two distances), to calibrate on two placements and judge on the third; and <robot>_all.yaml, every
placement (the in-sample floor: what the model class reaches on these placements at best).

MUKCa's published split (its README: trained on front, tested on side_right and window) needs no
campaign of its own: side_right and window are the shipped right and back-high under their older
names (byte for byte, SOURCE.txt "published split"), so problems/mukca_panda_published_split.yaml
trains on panda_1_front.yaml and tests on panda_1_right.yaml and panda_1_back-high.yaml."""
import csv
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
rows = defaultdict(list)
with open(HERE.parent / "mukca_pivot.csv", newline="") as f:
    for r in csv.DictReader(f):
        rows[(r["robot"], r["placement"], r["socket"])].append([r[f"q{i}"] for i in range(1, 8)])
placements = sorted({k[:2] for k in rows})
for robot, placement in placements:
    stem = f"{robot}_{placement}"
    for socket in ("0", "1"):
        with open(HERE / f"{stem}_hole{socket}.csv", "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow([f"q{i}" for i in range(1, 8)])
            w.writerows(rows[(robot, placement, socket)])
    (HERE / f"{stem}.yaml").write_text(
        f"# {robot}, tool placement '{placement}': ball seated in socket 0 and socket 1 (MUKCa data, MIT)\n"
        "blocks:\n"
        f"  - {{type: pivot, file: {stem}_hole0.csv, point: s0, sigma: 0.0001}}\n"
        f"  - {{type: pivot, file: {stem}_hole1.csv, point: s1, sigma: 0.0001}}\n"
        "  - {type: distance, between: [s0, s1], length: 0.050, sigma: 0.0001}   # printed to < 0.1 mm\n")

robots = sorted({r for r, _ in placements})
for robot in robots:
    own = [p for r, p in placements if r == robot]
    for left_out in own + [None]:
        lines = [f"# {robot}: every placement but '{left_out}' (MUKCa data, MIT)" if left_out else
                 f"# {robot}: every placement (MUKCa data, MIT)", "blocks:"]
        for p in own:
            if p == left_out:
                continue
            tag = p.replace("-", "_")
            for socket in ("0", "1"):
                lines.append(f"  - {{type: pivot, file: {robot}_{p}_hole{socket}.csv, point: {tag}_s{socket}, sigma: 0.0001}}")
            lines.append(f"  - {{type: distance, between: [{tag}_s0, {tag}_s1], length: 0.050, sigma: 0.0001}}")
        name = f"{robot}_without_{left_out}.yaml" if left_out else f"{robot}_all.yaml"
        (HERE / name).write_text("\n".join(lines) + "\n")
