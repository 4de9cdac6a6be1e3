"""The mesh study's summary from runs already made one by one (demshell bench cylinder
--grid N_AROUND N_ALONG [--graded ...] --out FOLDER/<mesh name>): reads
FOLDER/<mesh>/report.json for the meshes of demshell.impact_study.STUDY_SETS["full"]
that are there (the first of the folders given that has each), writes
FIRST_FOLDER/mesh_study.{md,json,png} as demshell bench cylinder --mesh-study does.

    python doc/studies/tube_crush/convergence.py results/study [results/conv85 ...]
"""
import json
import sys
from pathlib import Path

from demshell.impact_study import STUDY_SETS, mesh_study_summary, study_cases, study_row

if len(sys.argv) < 2:
    sys.exit(__doc__)
folders = [Path(a) for a in sys.argv[1:]]
rows = []
for role, case in study_cases(**STUDY_SETS["full"]):
    reports = [f / case.mesh_name / "report.json" for f in folders if (f / case.mesh_name / "report.json").is_file()]
    if reports:
        rows.append(study_row(role, json.loads(reports[0].read_text())))
    else:
        print(f"{case.mesh_name} ({role}): not run", file=sys.stderr)
mesh_study_summary(rows, out=folders[0])
print((folders[0] / "mesh_study.md").read_text())
