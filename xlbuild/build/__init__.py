"""One workbook, from the inputs to the file's bytes: the sheets (sheets/: each cell a formula
with its cached value), their charts (charts/), the scroll bars (sliders) and the form controls
Excel stores for them (controls), the VBA project (vba, macros), the exercise's blanks and
Tasks sheet (exercise), the request a teacher makes (request), XlsxWriter (writer, styles, fit)
and the atomic write (output).

May import xlbuild.core, NumPy and XlsxWriter; nothing of the classroom, the grading or the CLI.
"""
