"""xlbuild: the mass-spring teaching workbook of the paper, generated with live formulas."""
__version__ = "0.1.0"
