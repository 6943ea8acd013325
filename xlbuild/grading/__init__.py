"""Grading what students hand back, trusting nothing in a returned file: the gate that reads a
stranger's file within limits before anything opens it (gate), LibreOffice as the calculator,
one session for a batch (office, office_worker), what the checker reads and writes (expected),
each task judged by xlbuild's own build (judge, mistakes), a batch matched to its students
(check), and what it gives back: typed results (results), the table and JSON (report), the
feedback texts (feedback) and the gradebook files Moodle and Canvas import (gradebook).

May import xlbuild.classroom, xlbuild.build and xlbuild.core; nothing of the CLI.
"""
