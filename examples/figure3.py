"""Build the workbook of the paper's figure 3 from Python (the library API behind the CLI).

Run: python examples/figure3.py     -> figure3.xlsx in the current folder
Same as: xlbuild --m 1.9 --c 0.4 --k 51 --u0 5 --v0 1.6 -o figure3.xlsx
"""
from xlbuild.build.workbook import save
from xlbuild.core.params import Params

path = save(Params(m=1.9, c=0.4, k=51, u0=5, v0=1.6, dt=0.04), "figure3.xlsx")
print(path)
