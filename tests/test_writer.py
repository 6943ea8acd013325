"""xlbuild.build.writer.Worksheet overrides two private methods of XlsxWriter's: the digits of
a number cell, and a memo of each formula's stored text. The overrides hold only for the code
they were written against, so the tests pin it: the XlsxWriter versions pyproject.toml allows,
and the source of each overridden method as it was read when the override was last reviewed."""
from __future__ import annotations

import hashlib
import inspect
import io
import re
import tomllib
import zipfile
from pathlib import Path

import pytest
import xlsxwriter
import xlsxwriter.worksheet
from packaging.requirements import Requirement

from xlbuild.build import writer

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"
# sha256 of XlsxWriter's own source of each method writer.Worksheet overrides, as reviewed (3.3.6)
REVIEWED = {
    "_write_formula": "c9cc22e6efc1a2e19e03dc28a08437917ae0b4a81e95b6fd2016c7d30f25eb81",
    "_xml_number_element": "19208bbec2d01be9fea91bb516d601bcbaf2dd846ccc2672e52a6a903b971876",
}


def test_xlsxwriter_is_bounded_on_both_sides_and_installed_inside():
    with open(PYPROJECT, "rb") as f:
        deps = [Requirement(d) for d in tomllib.load(f)["project"]["dependencies"]]
    spec = next(d.specifier for d in deps if d.name.lower() == "xlsxwriter")
    assert {s.operator for s in spec} >= {">=", "<"}, f"XlsxWriter needs both bounds, got {spec}"
    assert spec.contains(xlsxwriter.__version__), (xlsxwriter.__version__, str(spec))


@pytest.mark.parametrize("name", sorted(REVIEWED))
def test_the_overridden_methods_are_the_code_that_was_reviewed(name):
    assert name in vars(writer.Worksheet), f"writer.Worksheet no longer overrides {name}: drop it here"
    source = inspect.getsource(getattr(xlsxwriter.worksheet.Worksheet, name))
    digest = hashlib.sha256(source.encode()).hexdigest()
    assert digest == REVIEWED[name], (
        f"XlsxWriter {xlsxwriter.__version__} changed Worksheet.{name}, which "
        f"xlbuild.build.writer.Worksheet overrides: read the new code, bring the override in line, "
        f"then put the new digest {digest} in REVIEWED")


def _sheet(cls, numbers) -> str:
    buf = io.BytesIO()
    wb = xlsxwriter.Workbook(buf, {"in_memory": True})
    ws = wb.add_worksheet(worksheet_class=cls)
    for row, x in enumerate(numbers):
        ws.write_number(row, 0, x)
    wb.close()
    with zipfile.ZipFile(buf) as z:
        return z.read("xl/worksheets/sheet1.xml").decode()


def test_a_number_is_stored_with_the_digits_that_read_back_to_it():
    """17 significant digits where 16 would move the value by a unit of the last place
    (0.1 + 0.2 is 0.30000000000000004, not 0.3); XlsxWriter's own 16 digits do move it."""
    numbers = [0.1 + 0.2, 1 / 3, 5.1, 250.0, -1e-300, 2.0 ** 0.5 * 1e20]
    stored = [float(v) for v in re.findall(r"<v>([^<]*)</v>", _sheet(writer.Worksheet, numbers))]
    assert stored == numbers
    plain = _sheet(xlsxwriter.worksheet.Worksheet, numbers)
    theirs = [float(v) for v in re.findall(r"<v>([^<]*)</v>", plain)]
    assert theirs != numbers  # so the override is what keeps them
