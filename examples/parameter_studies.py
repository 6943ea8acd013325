"""The paper's parameter studies (section 5, figures 13-15) as ready workbooks, one per case,
all with the same chart scales so that students can compare them side by side.

Run: python examples/parameter_studies.py [FOLDER]   (default: studies/)
"""
import sys
from pathlib import Path

from xlbuild.build.charts import Axes
from xlbuild.build.workbook import save
from xlbuild.core.params import Params

FIG2 = dict(m=5.1, c=2.3, k=250, u0=1.9, v0=1.6)
STUDIES = {
    "13a_stiffness_k8": dict(FIG2, k=8),
    "13b_stiffness_k37": dict(FIG2, k=37),
    "14a_damping_c0.3": dict(FIG2, c=0.3),
    "14b_no_damping_c0": dict(FIG2, c=0),
    "15a_u0_positive_v0_zero": dict(FIG2, u0=1.9, v0=0),
    "15b_u0_negative_v0_positive": dict(FIG2, u0=-1.9, v0=6),
}

folder = Path(sys.argv[1] if len(sys.argv) > 1 else "studies")
folder.mkdir(exist_ok=True)
same_scale = Axes(t_max=20, u_max=4, v_max=40)  # one scale for every study
for name, params in STUDIES.items():
    print(save(Params(**params), folder / f"figure{name}.xlsx", same_scale))
