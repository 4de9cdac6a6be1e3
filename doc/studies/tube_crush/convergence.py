"""The mesh study's summary from runs already made one by one (demshell bench cylinder
--grid N_AROUND N_ALONG --out FOLDER/N_AROUNDxN_ALONG): reads FOLDER/<mesh>/report.json
for the meshes of demshell.impact_study.study_cases() that are there, writes
FOLDER/mesh_study.{md,json,png} as demshell bench cylinder --mesh-study does.

    python doc/studies/tube_crush/convergence.py results/conv85
"""
import json
import sys
from pathlib import Path

from demshell.impact_study import STUDY_SPACING, mesh_study_summary, study_cases, study_row

if len(sys.argv) != 2:
    sys.exit(__doc__)
folder = Path(sys.argv[1])
rows = []
for role, case in study_cases():
    report = folder / case.mesh_name / "report.json"
    if report.is_file():
        rows.append(study_row(role, json.loads(report.read_text())))
    else:
        print(f"{case.mesh_name} ({role}): not run", file=sys.stderr)
mesh_study_summary(rows, out=folder, series_around=STUDY_SPACING[0])
print((folder / "mesh_study.md").read_text())
