"""Who handed a file in, as a platform's all-submissions zip names its entries
(../shared/research/lms-formats.md, read from the platforms' source):

- Moodle: 'Full Name_<unique id>_assignsubmission_file/<path>/<file>' (4.1 and later, in
  folders), 'Full Name_<unique id>_assignsubmission_file_/<path>/<file>' (3.1 to 4.0), or flat,
  'Full Name_<unique id>_assignsubmission_file_<file>'; online text is the plugin
  'onlinetext'. The unique id is Moodle's number for the student in this assignment (neither
  the user id nor the ID number); the full name has its '_' turned into spaces.
- Canvas: '<name>[_LATE]_<user id>_<attachment id>_<file>', the name the sortable name in lower
  case without its non-word characters ('doejane'); 'anon_<id>…' under anonymous grading; older
  versions wrote 'late'.

Any other entry is a loose file: nobody is named but by the file itself.
"""
from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass

MOODLE = re.compile(r"(?P<name>.+?)_(?P<id>[0-9]+)_assignsubmission_(?P<plugin>[a-z]+)(?:_(?P<rest>.*))?",
                    re.S)
CANVAS = re.compile(r"(?P<name>[^\W_]+)(?:_(?P<late>LATE|late))?_(?P<id>[0-9]+)_(?P<attachment>[0-9]+)_"
                    r"(?P<file>.+)", re.S)
CANVAS_ANONYMOUS = re.compile(r"anon_(?P<id>[^\W_]+)(?:_(?P<late>LATE|late))?_(?P<attachment>[0-9]+)_"
                              r"(?P<file>.+)", re.S)


BLIND = "Participant"  # Moodle's name for everyone under blind marking


@dataclass(frozen=True)
class Submitter:
    """Who the platform says handed an entry in: the platform ('moodle', 'canvas', or '' for a
    loose file), its id for the student (Moodle's unique id in the assignment, Canvas's user
    or anonymous id), the name as it wrote it ('' when anonymous), whether Canvas marked the
    submission late, Moodle's submission plugin ('file', 'onlinetext') and the file's own name."""

    platform: str
    id: str
    name: str
    late: bool
    plugin: str
    file: str

    @property
    def anonymous(self) -> bool:
        """Whether the platform hides who it is: Canvas's anonymous grading, Moodle's blind
        marking (every name 'Participant')."""
        return self.platform == "canvas" and not self.name or \
            self.platform == "moodle" and self.name == BLIND


def submitter(entry: str) -> Submitter:
    """The Submitter of a zip entry's path ('Jane Doe_123_assignsubmission_file/spring.xlsx')."""
    head, _, below = entry.partition("/")
    file = entry.rpartition("/")[2]
    m = MOODLE.fullmatch(head)
    if m and (below or m["rest"]):  # in a folder, or flat with the file after the plugin
        own = file if below else m["rest"] or ""
        return Submitter("moodle", m["id"], m["name"].strip(), False, m["plugin"], own)
    if not below:
        for pattern in (CANVAS_ANONYMOUS, CANVAS):
            c = pattern.fullmatch(head)
            if c:
                name = "" if pattern is CANVAS_ANONYMOUS else c["name"]
                return Submitter("canvas", c["id"], name, c["late"] is not None, "file", c["file"])
    return Submitter("", "", "", False, "", file)


def same_person(platform_name: str, full_name: str) -> bool:
    """Whether the name a platform wrote is this roster name: Moodle's full name with any case,
    accents and spacing; Canvas's sortable name squeezed ('doejane') against 'Jane Doe' or
    'Doe, Jane' in either order."""
    a, b = _squeezed(platform_name), _squeezed(full_name)
    if not a or not b:
        return False
    if a == b:
        return True
    words = [_squeezed(w) for w in re.split(r"[\s,]+", full_name) if _squeezed(w)]
    return len(words) > 1 and a == "".join(words[1:] + words[:1])


def _squeezed(text: str) -> str:
    """Letters and digits only, accents and case folded: 'Inês Côrte-Real' -> 'inescortereal'."""
    flat = unicodedata.normalize("NFKD", text)
    return "".join(c for c in flat if c.isalnum() and not unicodedata.combining(c)).casefold()
