"""The class set: rosters as Moodle, Canvas and plain CSV give them (roster), each student's
parameters from (seed, id) (variants), one workbook per student built on every core and moved
into place only complete (classset), and the manifest and key beside them (manifest).

May import xlbuild.build and xlbuild.core; nothing of the grading or the CLI.
"""
