"""The paper's parameter studies (section 5: figures 13-15, and an over-damped case) as ready
workbooks, one per case, all with the same chart scales so that students can compare them side
by side. The list is templates/studies.toml (xlbuild.core.studies).

Run: python examples/parameter_studies.py [FOLDER]   (default: studies/)
"""
import sys
from pathlib import Path

from xlbuild.build.charts import Axes
from xlbuild.build.workbook import save
from xlbuild.core.params import Params
from xlbuild.core.studies import studies

folder = Path(sys.argv[1] if len(sys.argv) > 1 else "studies")
folder.mkdir(exist_ok=True)
same_scale = Axes(t_max=20, u_max=4, v_max=40)  # one scale for every study
for name, params in studies().items():
    print(save(Params(**params), folder / f"{name}.xlsx", same_scale))
