"""What every loop shares and none owns: the inputs and their ranges (params), the physics in
plain NumPy (model), where each quantity lives (layout, address), every word by language
(texts), the exercise's task catalogue (tasks), the errors (errors) and text from strangers
(strangers).

Imports the standard library, NumPy and its own modules only: no spreadsheet library, no
word a student reads in the model. Every other package imports from here; this one from none.
"""
