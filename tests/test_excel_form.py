"""Form controls stored as Excel 2010+ stores them, checked against what Excel-saved files do.

The facts are those of ../shared/research/excel-form-controls.md (13 Excel-saved samples, 277
ctrlProp parts, 81 controls with macros) and the Excel 16 sample quoted in form-controls.md
§1.1; they are restated where each check is made. The Open XML SDK's rules (test_openxml_audit)
cannot see most of them: a package may be schema-valid and still differ from Excel's form, so a
change that drifts from it fails here.

The package is read by tests/support/excel_parts.py (zipfile and ElementTree only, every part
found by following relationships: package -> workbook -> sheet -> its drawing, VML and ctrlProp
parts). Each check
returns a list of problems (empty when the sheet is in Excel's form); the self-tests at the end
run the same checks on a small package written in Excel's form, and on copies of it broken one
way at a time, to show that each check accepts Excel's form and reports a drift from it.
"""
from __future__ import annotations

import re

import pytest
from excel_parts import (
    A14,
    CT,
    CTRL_PROP_TYPE,
    FORM_TYPES,
    MAIN,
    MC,
    PKG_REL,
    X14,
    XDR,
    A,
    Book,
    O,
    R,
    Sheet,
    Twin,
    V,
    VmlControl,
    X,
    Xml,
    anchor_ends,
    as_int,
    q,
    read_sheet,
    shape_number,
    short,
)

from xlbuild.build.workbook import save
from xlbuild.core.params import Params

COMPAT_EXT = "{63B3BB69-23CF-44E3-9099-C40C66FF867C}"
# Requires="p" names a prefix that must be in scope with this namespace (ECMA-376 Part 3).
REQUIRED_NS = {"x14": X14, "a14": A14}

# The macros the issue names: in the .xlsm every scroll bar runs ResetAnimation and the
# Animation button runs Animate (templates/vba/Animation.bas defines both as Public Sub);
# in the .xlsx no control runs a macro.
MACROS = {".xlsm": {"Scroll": "ResetAnimation", "Button": "Animate"}, ".xlsx": {}}
# The defaults of CT_FormControlPr ([MS-XLSX] §5.4) and of the VML x:ClientData elements, for
# a value left out (Excel writes no min="0": Control.xlsm's spinner).
VALUES = (("FmlaLink", "fmlaLink", None), ("Min", "min", "0"), ("Max", "max", "100"),
          ("Inc", "inc", "1"), ("Page", "page", "10"), ("Val", "val", "0"))
EMU_PER_PIXEL = 9525  # Control.xlsm: VML 26 px <-> x14 colOff 247650, 13 px <-> 123825 ...

# CT_Worksheet's xsd:sequence, ECMA-376 Part 1 §18.3.1.99; only conditionalFormatting repeats.
WORKSHEET_ORDER = (
    "sheetPr", "dimension", "sheetViews", "sheetFormatPr", "cols", "sheetData", "sheetCalcPr",
    "sheetProtection", "protectedRanges", "scenarios", "autoFilter", "sortState",
    "dataConsolidate", "customSheetViews", "mergeCells", "phoneticPr", "conditionalFormatting",
    "dataValidations", "hyperlinks", "printOptions", "pageMargins", "pageSetup", "headerFooter",
    "rowBreaks", "colBreaks", "customProperties", "cellWatches", "ignoredErrors", "smartTags",
    "drawing", "legacyDrawing", "legacyDrawingHF", "drawingHF", "picture", "oleObjects",
    "controls", "webPublishItems", "tableParts", "extLst")
REPEATING = {"conditionalFormatting"}

NAME_ID = re.compile(r"[A-Za-z0-9_]+")  # Excel's ids: no raw space, no non-ASCII character


# -- the checks: each returns the sheet's problems -------------------------------------------------
def check_macros(sheet: Sheet) -> list[str]:
    """Fact 1: a control's macro is `<x:FmlaMacro>[0]!Name</x:FmlaMacro>` in the VML and
    `macro="[0]!Name"` on the <controlPr> of its <control>; no ctrlProp part carries a macro
    (CT_FormControlPr declares none; 62629_target.xlsm's button ctrlProp reads only
    objectType="Button" lockText="1"). A build without macros has none anywhere: no FmlaMacro,
    no controlPr macro, and its DrawingML copies have an empty macro="" as Excel writes."""
    problems = []
    for c in sheet.controls:
        want = MACROS[sheet.book.suffix].get(c.kind)
        what = f"{sheet.name}: {c.kind} {c.id!r}"
        fmla = [el.text for el in c.client.iter(q(X, "FmlaMacro"))]
        if want is None and fmla:
            problems.append(f"{what}: VML <x:FmlaMacro> {fmla}, but this build runs no macro")
        if want is not None and fmla != [f"[0]!{want}"]:
            problems.append(f"{what}: VML <x:FmlaMacro> {fmla}, want ['[0]!{want}']")
        for entry in sheet.entries_for(c.number):
            pr = entry.control.find(q(MAIN, "controlPr"))
            macro = pr.get("macro") if pr is not None else None
            if want is None and macro is not None:
                problems.append(f"{what}: <controlPr macro={macro!r}>, but this build runs none")
            if want is not None and macro != f"[0]!{want}":
                problems.append(f"{what}: <controlPr macro={macro!r}>, want '[0]!{want}'")
        if want is not None and not sheet.entries_for(c.number):
            problems.append(f"{what}: no <control> entry, so no <controlPr macro='[0]!{want}'>")
        if want is None:
            for twin in sheet.twins_for(c.number):
                sp = next(twin.top.iter(q(XDR, "sp")), None)
                if sp is not None and sp.get("macro"):
                    problems.append(f"{what}: its DrawingML copy has macro={sp.get('macro')!r}")
    for part in sheet.ctrl_props():
        problems += ctrl_prop_macro_problems(sheet.book, part)
    return problems


def ctrl_prop_macro_problems(book: Book, part: str) -> list[str]:
    if part not in book.parts:
        return []  # a dangling relationship: reported by check_entries
    return [f"{part}: <{el.tag.split('}')[-1]}> has {attr.split('}')[-1]}={value!r}; a ctrlProp "
            "part has no macro attribute (the macro goes on <controlPr macro>)"
            for el in book.xml(part).root.iter() for attr, value in el.attrib.items()
            if "macro" in attr.split("}")[-1].lower()]


def check_entries(sheet: Sheet) -> list[str]:
    """Fact 1 and form-controls.md §1.1: each VML form control has one <control shapeId=N> in
    the sheet's <controls>, which sits in mc:AlternateContent/mc:Choice Requires="x14", each
    <control> in its own inner AlternateContent/Choice Requires="x14" (no mc:Fallback for form
    controls); its r:id is a ctrlProp relationship to a part whose <formControlPr objectType>
    is the VML ObjectType (a button's with lockText="1"), and for a scroll bar or spinner
    fmlaLink/min/max/inc/page/val and horiz agree with the VML's (defaults where left out)."""
    problems = []
    for block in sheet.blocks:
        choices = block.findall(q(MC, "Choice"))
        if [c.get("Requires") for c in choices] != ["x14"]:
            problems.append(f"{sheet.name}: <controls> in mc:Choice Requires="
                            f"{[c.get('Requires') for c in choices]}, want one Requires='x14'")
        for controls in block.iter(q(MAIN, "controls")):
            for child in controls:
                inner = child.findall(q(MC, "Choice"))
                if (child.tag != q(MC, "AlternateContent") or len(child) != 1 or len(inner) != 1
                        or inner[0].get("Requires") != "x14"
                        or [g.tag for g in inner[0]] != [q(MAIN, "control")]):
                    problems.append(f"{sheet.name}: a child of <controls> is not an "
                                    "mc:AlternateContent holding one mc:Choice Requires='x14' "
                                    "with one <control> (and no mc:Fallback)")
    if len(sheet.blocks) > 1:
        problems.append(f"{sheet.name}: {len(sheet.blocks)} <controls> blocks, want one")
    for c in sheet.controls:
        what = f"{sheet.name}: {c.kind} {c.id!r}"
        entries = sheet.entries_for(c.number) if c.number is not None else []
        if len(entries) != 1:
            problems.append(f"{what}: {len(entries)} <control shapeId={c.number}> entries, want 1")
            continue
        entry = entries[0]
        if not any(entry.control in set(b.iter()) for b in sheet.blocks):
            problems.append(f"{what}: its <control> is not inside the x14 <controls> block")
        if entry.prop_part is None or entry.prop_part not in sheet.book.parts:
            problems.append(f"{what}: <control r:id={entry.control.get(q(R, 'id'))!r}> does not "
                            "resolve to a ctrlProp part")
            continue
        prop = sheet.book.xml(entry.prop_part).root
        where = f"{what} ({entry.prop_part})"
        if prop.tag != q(X14, "formControlPr"):
            problems.append(f"{where}: root <{short(prop.tag)}>, want x14:formControlPr")
        if prop.get("objectType") != c.kind:
            problems.append(f"{where}: objectType={prop.get('objectType')!r}, VML {c.kind!r}")
        if c.kind == "Button" and prop.get("lockText") != "1":
            problems.append(f"{where}: lockText={prop.get('lockText')!r}, want '1' as Excel")
        if c.kind in ("Scroll", "Spin"):
            for tag, attr, default in VALUES:
                vml = c.client.findtext(q(X, tag))
                vml = default if vml is None else vml.strip()
                got = prop.get(attr, default)
                if vml != got:
                    problems.append(f"{where}: {attr}={got!r}, VML <x:{tag}> {vml!r}")
            horiz = c.client.find(q(X, "Horiz"))
            vml_h = horiz is not None and (horiz.text or "").strip().lower() in ("", "true", "t")
            prop_h = prop.get("horiz", "0").lower() in ("1", "true")
            if vml_h != prop_h:
                problems.append(f"{where}: horiz={prop.get('horiz')!r}, VML horizontal={vml_h}")
    return problems


def check_twins(sheet: Sheet) -> list[str]:
    """Fact 2: every control has a hidden DrawingML copy in the sheet's drawing part (the one
    <drawing r:id> names, beside the charts): mc:AlternateContent > mc:Choice Requires="a14"
    (a14 = drawing/2010/main in scope) > xdr:twoCellAnchor > from, to, xdr:sp, xdr:clientData;
    the sp's cNvPr has id=N (the control's shapeId), the control's name, hidden="1" and an
    a:ext {63B3BB69-...} holding <a14:compatExt spid="_x0000_sN"/>; spPr bwMode="auto" with a
    zero-size xfrm, prstGeom rect, noFill, ln w=9525; then an empty mc:Fallback. Its from/to
    cells are the control's x14 anchor cells and the VML x:Anchor cells."""
    problems = []
    if sheet.controls and sheet.drawing not in sheet.book.parts:
        return [f"{sheet.name}: form controls but no drawing part for their DrawingML copies"]
    drawing = sheet.book.xml(sheet.drawing) if sheet.drawing else None
    for c in sheet.controls:
        what = f"{sheet.name}: {c.kind} {c.id!r}"
        twins = sheet.twins_for(c.number) if c.number is not None else []
        if len(twins) != 1:
            problems.append(f"{what}: {len(twins)} DrawingML copies with cNvPr id={c.number} "
                            f"in {sheet.drawing}, want 1")
            continue
        problems += [f"{what}: DrawingML copy: {p}" for p in twin_problems(twins[0], drawing, c)]
        entries = sheet.entries_for(c.number)
        x14 = entries[0].anchor() if len(entries) == 1 else None
        twin = anchor_ends(next(twins[0].top.iter(q(XDR, "twoCellAnchor")), None), XDR)
        cells = lambda a: None if a is None else tuple((e[0], e[2]) for e in a)  # noqa: E731
        if not (cells(twin) == cells(x14) == c.cells()) or twin is None:
            problems.append(f"{what}: (col, row) from/to of the DrawingML copy {cells(twin)}, "
                            f"of the x14 anchor {cells(x14)}, of the VML x:Anchor {c.cells()}")
        name = entries[0].control.get("name") if len(entries) == 1 else None
        cnvpr_name = twins[0].cnvpr.get("name") if twins[0].cnvpr is not None else None
        if name is not None and cnvpr_name != name:
            problems.append(f"{what}: DrawingML copy named {cnvpr_name!r}, <control> {name!r}")
    return problems


def twin_problems(twin: Twin, drawing: Xml, c: VmlControl) -> list[str]:
    out = []
    top = twin.top
    if top.tag != q(MC, "AlternateContent"):
        return [f"<{short(top.tag)}> at the top of the drawing, want mc:AlternateContent"]
    kids = [short(k.tag) for k in top]
    if kids != ["mc:Choice", "mc:Fallback"]:
        out.append(f"AlternateContent holds {kids}, want mc:Choice then mc:Fallback")
    choice, fallback = top.find(q(MC, "Choice")), top.find(q(MC, "Fallback"))
    if fallback is not None and (len(fallback) or (fallback.text or "").strip()):
        out.append("mc:Fallback is not empty")
    if choice is None:
        return out
    if choice.get("Requires") != "a14":
        out.append(f"mc:Choice Requires={choice.get('Requires')!r}, want 'a14'")
    if drawing.scope[choice].get("a14") != A14:
        out.append(f"prefix a14 at the mc:Choice is {drawing.scope[choice].get('a14')!r}, "
                   f"want {A14}")
    anchors = [k for k in choice]
    if [short(k.tag) for k in anchors] != ["xdr:twoCellAnchor"]:
        return out + [f"mc:Choice holds {[short(k.tag) for k in anchors]}, "
                      "want one xdr:twoCellAnchor"]
    parts = [short(k.tag) for k in anchors[0]]
    if parts != ["xdr:from", "xdr:to", "xdr:sp", "xdr:clientData"]:
        out.append(f"twoCellAnchor holds {parts}, want xdr:from, to, sp, clientData")
    sp = anchors[0].find(q(XDR, "sp"))
    if sp is None:
        return out
    cnvpr = sp.find(f"{q(XDR, 'nvSpPr')}/{q(XDR, 'cNvPr')}")
    if cnvpr is None or cnvpr is not twin.cnvpr:
        return out + ["a14:compatExt is not in the xdr:sp's xdr:nvSpPr/xdr:cNvPr"]
    if cnvpr.get("hidden") != "1":
        out.append(f"cNvPr hidden={cnvpr.get('hidden')!r}, want '1'")
    exts = [e for e in cnvpr.iter(q(A, "ext")) if twin.compat in set(e.iter())]
    if cnvpr.find(q(A, "extLst")) is None or not exts or exts[0].get("uri") != COMPAT_EXT:
        out.append(f"a14:compatExt not in cNvPr/a:extLst/a:ext uri={COMPAT_EXT}")
    if twin.compat.get("spid") != f"_x0000_s{c.number}":
        out.append(f"a14:compatExt spid={twin.compat.get('spid')!r}, want '_x0000_s{c.number}'")
    sppr = sp.find(q(XDR, "spPr"))
    if sppr is None:
        return out + ["no xdr:spPr"]
    if sppr.get("bwMode") != "auto":
        out.append(f"spPr bwMode={sppr.get('bwMode')!r}, want 'auto'")
    ext = sppr.find(f"{q(A, 'xfrm')}/{q(A, 'ext')}")
    if ext is None or (ext.get("cx"), ext.get("cy")) != ("0", "0"):
        out.append("spPr has no zero-size a:xfrm (a:ext cx=0 cy=0)")
    geom = sppr.find(q(A, "prstGeom"))
    if geom is None or geom.get("prst") != "rect":
        out.append("spPr has no a:prstGeom prst='rect'")
    if sppr.find(q(A, "noFill")) is None:
        out.append("spPr has no a:noFill")
    ln = sppr.find(q(A, "ln"))
    if ln is None or ln.get("w") != "9525":
        out.append(f"spPr a:ln w={None if ln is None else ln.get('w')!r}, want '9525'")
    return out


def check_anchor_offsets(sheet: Sheet) -> list[str]:
    """Control.xlsm (Excel 16): the x14 <anchor> holds the VML x:Anchor's pixel offsets in EMU
    (26 px -> colOff 247650 = 26 x 9525, 13 -> 123825, 60 -> 571500, 19 -> 180975), and the
    DrawingML copy's from/to are the x14 anchor's, offsets included."""
    problems = []
    for c in sheet.controls:
        entries = sheet.entries_for(c.number) if c.number is not None else []
        if len(entries) != 1 or c.anchor is None:
            continue  # reported by check_entries / check_ids
        a = c.anchor
        from_vml = ((a[0], a[1] * EMU_PER_PIXEL, a[2], a[3] * EMU_PER_PIXEL),
                    (a[4], a[5] * EMU_PER_PIXEL, a[6], a[7] * EMU_PER_PIXEL))
        x14 = entries[0].anchor()
        if x14 != from_vml:
            problems.append(f"{sheet.name}: {c.id!r}: x14 anchor {x14}, VML x:Anchor in EMU "
                            f"{from_vml}")
        for twin in sheet.twins_for(c.number):
            got = anchor_ends(next(twin.top.iter(q(XDR, "twoCellAnchor")), None), XDR)
            if got != x14:
                problems.append(f"{sheet.name}: {c.id!r}: DrawingML copy's from/to {got}, "
                                f"x14 anchor {x14}")
    return problems


def check_one_style(sheet: Sheet) -> list[str]:
    """Fact 3: a sheet never mixes the two storage styles. With an x14 <controls> block every
    VML form control (buttons included) has its <control>, ctrlProp and DrawingML copy, with as
    many of each as there are controls, and none without a VML shape; without one (Excel 2007,
    button07.xlsm) the sheet has no <control>, no ctrlProp and no DrawingML copy."""
    vml = sorted(c.number for c in sheet.controls if c.number is not None)
    entries = sorted(e.shape_id for e in sheet.entries if e.shape_id is not None)
    props = sorted(e.prop_part for e in sheet.entries if e.prop_part)
    twins = sorted(t.number for t in sheet.twins if t.number is not None)
    counts = (len(sheet.controls), len(sheet.entries), len(sheet.ctrl_props()), len(sheet.twins))
    if sheet.blocks:
        if not (vml == entries == twins) or len(set(counts)) != 1 or props != sorted(
                sheet.ctrl_props()):
            return [f"{sheet.name}: mixed styles: VML form controls {vml}, <control> entries "
                    f"{entries}, DrawingML copies {twins}; counts (VML, <control>, ctrlProp "
                    f"relationships, copies) {counts}; ctrlProps used {props} of "
                    f"{sorted(sheet.ctrl_props())}"]
    elif sheet.entries or sheet.ctrl_props() or sheet.twins:
        return [f"{sheet.name}: no x14 <controls> block, yet <control> entries {entries}, "
                f"ctrlProps {sheet.ctrl_props()}, DrawingML copies {twins}"]
    return []


def check_ids(sheet: Sheet) -> list[str]:
    """Facts 4 and 7: a VML shape id is `_x0000_sN` or a name with spaces as `_x0020_` (no raw
    space, no non-ASCII character: [A-Za-z0-9_]+); an o:spid is `_x0000_sN`; each shape's N lies
    in its VML part's o:idmap block (data=b: b*1024+1 .. b*1024+1024) and is used once in the
    workbook; the readable name is the <control name> (not empty)."""
    problems, blocks = [], []
    if sheet.vml_shapes:
        layout = sheet.book.xml(sheet.vml).root.find(f"{q(O, 'shapelayout')}/{q(O, 'idmap')}")
        data = layout.get("data", "") if layout is not None else ""
        blocks = [as_int(b) for b in data.split(",") if b.strip()]
        if not blocks or None in blocks:
            problems.append(f"{sheet.name}: {sheet.vml}: o:idmap data={data!r}, no id block")
            blocks = []
    others = [n for s in sheet.book.sheets() if s != sheet.name
              for n in _shape_numbers(read_sheet(sheet.book, s))]
    mine = _shape_numbers(sheet)
    for shape in sheet.vml_shapes:
        sid, spid = shape.get("id", ""), shape.get(q(O, "spid"))
        what = f"{sheet.name}: VML shape id={sid!r}"
        if not NAME_ID.fullmatch(sid):
            problems.append(f"{what}: not _x0000_sN nor a name of [A-Za-z0-9_] (spaces as _x0020_)")
        if spid is not None and shape_number(spid) is None:
            problems.append(f"{what}: o:spid={spid!r}, want _x0000_sN")
        if None not in (spid, shape_number(sid)) and shape_number(sid) != shape_number(spid):
            problems.append(f"{what}: o:spid={spid!r} names another shape")
        number = shape_number(spid) if spid is not None else shape_number(sid)
        kind = (shape.find(q(X, "ClientData")).get("ObjectType")
                if shape.find(q(X, "ClientData")) is not None else None)
        if number is None:
            if kind in FORM_TYPES:
                problems.append(f"{what}: a form control with no _x0000_sN id or o:spid")
            continue
        if blocks and not any(b * 1024 < number <= b * 1024 + 1024 for b in blocks):
            problems.append(f"{what}: N={number} outside the o:idmap block(s) {blocks}")
        if mine.count(number) > 1 or number in others:
            problems.append(f"{what}: N={number} used by another shape of the workbook")
    for entry in sheet.entries:
        if not (entry.control.get("name") or "").strip():
            problems.append(f"{sheet.name}: <control shapeId={entry.shape_id}> has no name")
    return problems


def _shape_numbers(sheet: Sheet) -> list[int]:
    out = []
    for shape in sheet.vml_shapes:
        spid = shape.get(q(O, "spid"))
        n = shape_number(spid) if spid is not None else shape_number(shape.get("id"))
        if n is not None:
            out.append(n)
    return out


def check_order(sheet: Sheet) -> list[str]:
    """Fact 6: the worksheet's children keep CT_Worksheet's order (§18.3.1.99), an
    mc:AlternateContent counting as the element its mc:Choice holds (<controls>); only
    conditionalFormatting repeats; every prefix an mc:Choice Requires is in scope there with
    its namespace (x14), and mc, x14, xdr are the namespaces Excel uses for the block."""
    problems, names = [], []
    for child in sheet.root:
        if child.tag == q(MC, "AlternateContent"):
            choice = child.find(q(MC, "Choice"))
            inner = list(choice) if choice is not None else []
            tag = inner[0].tag if inner else "(empty mc:AlternateContent)"
        else:
            tag = child.tag
        name = tag.split("}")[-1] if tag.startswith(f"{{{MAIN}}}") else short(tag)
        if name not in WORKSHEET_ORDER:
            problems.append(f"{sheet.name}: <{name}> is not a CT_Worksheet child")
            continue
        names.append(name)
    for before, after in zip(names, names[1:]):
        if WORKSHEET_ORDER.index(after) < WORKSHEET_ORDER.index(before):
            problems.append(f"{sheet.name}: <{after}> after <{before}>: out of CT_Worksheet order")
    for n in set(names) - REPEATING:
        if names.count(n) > 1:
            problems.append(f"{sheet.name}: <{n}> {names.count(n)} times, at most once")
    for el in sheet.root.iter(q(MC, "Choice")):
        for prefix in (el.get("Requires") or "").split():
            got = sheet.xml.scope[el].get(prefix)
            want = REQUIRED_NS.get(prefix)
            if got is None or (want and got != want):
                problems.append(f"{sheet.name}: mc:Choice Requires={prefix!r}, but {prefix!r} is "
                                f"{'not declared' if got is None else got} there")
    if sheet.blocks:
        used = {el.tag.split("}")[0][1:] for b in sheet.blocks for el in b.iter()}
        for ns in (MC, XDR):
            if ns not in used:
                problems.append(f"{sheet.name}: the <controls> block uses no element of {ns}")
    return problems


CHECKS = {"macro placement": check_macros, "x14 control entries": check_entries,
          "DrawingML copies": check_twins, "anchor offsets": check_anchor_offsets,
          "one style per sheet": check_one_style, "VML ids": check_ids,
          "worksheet order and namespaces": check_order}


def all_problems(book: Book) -> list[str]:
    """Every check on every sheet, and no macro attribute on any ctrlProp part of the book."""
    out = [p for name in book.sheets() for check in CHECKS.values()
           for p in check(read_sheet(book, name))]
    return out + [p for part in sorted(book.ctrl_prop_parts())
                  for p in ctrl_prop_macro_problems(book, part)]


# -- the workbooks ------------------------------------------------------------------------------
WIDE = dict(m=0.001, c=400, k=90000)  # every MassSpring bar's range widened from the CLI
BUILDS = {"default.xlsx": {}, "default.xlsm": {}, "widened.xlsx": WIDE, "widened.xlsm": WIDE}
SHEETS = ["MassSpring", "TimeState"]


@pytest.fixture(scope="module")
def books(tmp_path_factory) -> dict[str, Book]:
    out = tmp_path_factory.mktemp("excel_form")
    return {name: Book.read(save(Params(**p), out / name)) for name, p in BUILDS.items()}


def _sheet(books, build, sheet) -> Sheet:
    return read_sheet(books[build], sheet)


def _report(problems: list[str]) -> str:
    return f"{len(problems)} difference(s) from Excel's form:\n  " + "\n  ".join(problems)


sheets_of_builds = pytest.mark.parametrize("build,sheet",
                                           [(b, s) for b in BUILDS for s in SHEETS])


# One fact of excel-form-controls.md per check, each a test of its own on every sheet and build.
FACTS = {
    # in the .xlsm each scroll bar runs ResetAnimation and the button Animate, on <controlPr
    # macro> and in the VML's <x:FmlaMacro>; no ctrlProp part has a macro; the .xlsx has none
    "macro placement": check_macros,
    # every VML form control has its <control> (own AlternateContent) and a ctrlProp part of its
    # objectType whose numbers are the VML's
    "x14 entry and ctrlProp": check_entries,
    # every VML form control has one hidden DrawingML copy of Excel's form in the sheet's drawing
    # part, with its shape id, name and cells
    "hidden DrawingML copy": check_twins,
    # the x14 anchor and the DrawingML copy hold the VML anchor's offsets in EMU
    "anchor offsets in pixels and EMU": check_anchor_offsets,
    # as many <control> entries, ctrlProps and DrawingML copies as VML controls, same ids
    "one style per sheet": check_one_style,
    # VML ids _x0000_sN or [A-Za-z0-9_] names, N in the o:idmap block and unique, the name in
    # <control name>
    "Excel's VML ids": check_ids,
    # the worksheet's children in CT_Worksheet order, the Requires prefixes declared
    "CT_Worksheet order": check_order,
}


@sheets_of_builds
@pytest.mark.parametrize("fact", FACTS)
def test_each_control_is_stored_as_excel_stores_it(books, build, sheet, fact):
    problems = FACTS[fact](_sheet(books, build, sheet))
    assert not problems, _report(problems)


@pytest.mark.parametrize("build", BUILDS)
def test_no_ctrl_prop_part_of_the_package_has_a_macro_attribute(books, build):
    """Every ctrlProp part (by relationship or by content type) is free of any *macro*
    attribute, whichever sheet it belongs to."""
    book = books[build]
    problems = [p for part in sorted(book.ctrl_prop_parts())
                for p in ctrl_prop_macro_problems(book, part)]
    assert book.ctrl_prop_parts(), "no ctrlProp part at all: nothing checked"
    assert not problems, _report(problems)


@pytest.mark.parametrize("build", BUILDS)
def test_the_checks_have_controls_to_check(books, build):
    """The checks above are not vacuous: both sheets have scroll bars, and the .xlsm (only it)
    has one Animation button, on MassSpring."""
    sheets = {s: read_sheet(books[build], s) for s in SHEETS}
    kinds = {s: [c.kind for c in sh.controls] for s, sh in sheets.items()}
    assert all("Scroll" in k for k in kinds.values()), kinds
    buttons = [(s, c.id) for s, sh in sheets.items() for c in sh.controls if c.kind == "Button"]
    if build.endswith(".xlsm"):
        assert [s for s, _ in buttons] == ["MassSpring"], kinds
    else:
        assert buttons == [], kinds


# -- the checks can fail: a package in Excel's form, then broken one way at a time --------------
def _twin(n: int, name: str, cells: tuple[int, int, int, int, int, int, int, int]) -> str:
    c0, x0, r0, y0, c1, x1, r1, y1 = cells
    e = EMU_PER_PIXEL
    return (
        f'<mc:AlternateContent xmlns:mc="{MC}"><mc:Choice xmlns:a14="{A14}" Requires="a14">'
        f'<xdr:twoCellAnchor><xdr:from><xdr:col>{c0}</xdr:col><xdr:colOff>{x0 * e}</xdr:colOff>'
        f'<xdr:row>{r0}</xdr:row><xdr:rowOff>{y0 * e}</xdr:rowOff></xdr:from><xdr:to>'
        f'<xdr:col>{c1}</xdr:col><xdr:colOff>{x1 * e}</xdr:colOff><xdr:row>{r1}</xdr:row>'
        f'<xdr:rowOff>{y1 * e}</xdr:rowOff></xdr:to><xdr:sp macro="" textlink=""><xdr:nvSpPr>'
        f'<xdr:cNvPr id="{n}" name="{name}" hidden="1"><a:extLst><a:ext uri="{COMPAT_EXT}">'
        f'<a14:compatExt spid="_x0000_s{n}"/></a:ext></a:extLst></xdr:cNvPr><xdr:cNvSpPr/>'
        '</xdr:nvSpPr><xdr:spPr bwMode="auto"><a:xfrm><a:off x="0" y="0"/><a:ext cx="0" cy="0"/>'
        '</a:xfrm><a:prstGeom prst="rect"><a:avLst/></a:prstGeom><a:noFill/><a:ln w="9525">'
        '<a:miter lim="800000"/><a:headEnd/><a:tailEnd/></a:ln></xdr:spPr></xdr:sp>'
        '<xdr:clientData/></xdr:twoCellAnchor></mc:Choice><mc:Fallback/></mc:AlternateContent>\n')


def _control(n: int, rid: str, name: str, macro: str, cells) -> str:
    c0, x0, r0, y0, c1, x1, r1, y1 = cells
    e = EMU_PER_PIXEL
    return (
        f'<mc:AlternateContent xmlns:mc="{MC}"><mc:Choice Requires="x14"><control shapeId="{n}" '
        f'r:id="{rid}" name="{name}"><controlPr defaultSize="0" print="0" autoFill="0" '
        f'autoPict="0" macro="{macro}"><anchor moveWithCells="1" sizeWithCells="1"><from>'
        f'<xdr:col>{c0}</xdr:col><xdr:colOff>{x0 * e}</xdr:colOff><xdr:row>{r0}</xdr:row>'
        f'<xdr:rowOff>{y0 * e}</xdr:rowOff></from><to><xdr:col>{c1}</xdr:col>'
        f'<xdr:colOff>{x1 * e}</xdr:colOff><xdr:row>{r1}</xdr:row><xdr:rowOff>{y1 * e}'
        '</xdr:rowOff></to></anchor></controlPr></control></mc:Choice></mc:AlternateContent>\n')


BUTTON_CELLS, BAR_CELLS = (2, 10, 5, 5, 3, 20, 6, 5), (7, 26, 19, 13, 7, 60, 28, 19)
_REL = "http://schemas.openxmlformats.org/officeDocument/2006/relationships/"


def excel_form_package() -> dict[str, str]:
    """A one-sheet package with a button (Animate), a scroll bar (ResetAnimation) and a comment,
    written as the samples of the research note are (62629_target.xlsm, Control.xlsm)."""
    def rels(*rows):
        return (f'<Relationships xmlns="{PKG_REL}">' + "".join(
            f'<Relationship Id="{i}" Type="{_REL}{t}" Target="{target}"/>'
            for i, t, target in rows) + "</Relationships>")
    bar = ('<x:FmlaLink>$K$22</x:FmlaLink><x:Val>51</x:Val><x:Min>0</x:Min><x:Max>200</x:Max>'
           '<x:Inc>1</x:Inc><x:Page>9</x:Page><x:Horiz/><x:Dx>22</x:Dx>')
    anchor = lambda cells: ", ".join(map(str, cells))  # noqa: E731
    return {
        "[Content_Types].xml": f'<Types xmlns="{CT}">' + "".join(
            f'<Override PartName="/xl/ctrlProps/ctrlProp{i}.xml" ContentType="{CTRL_PROP_TYPE}"/>'
            for i in (1, 2)) + "</Types>",
        "_rels/.rels": rels(("rId1", "officeDocument", "xl/workbook.xml")),
        "xl/workbook.xml": f'<workbook xmlns="{MAIN}" xmlns:r="{R}"><sheets><sheet name="Sheet1" '
                           'sheetId="1" r:id="rId1"/></sheets></workbook>',
        "xl/_rels/workbook.xml.rels": rels(("rId1", "worksheet", "worksheets/sheet1.xml")),
        "xl/worksheets/sheet1.xml": (
            f'<worksheet xmlns="{MAIN}" xmlns:r="{R}" xmlns:xdr="{XDR}" xmlns:x14="{X14}" '
            f'xmlns:mc="{MC}">\n<sheetData/>\n<pageMargins left="0.7" right="0.7" top="0.75" '
            'bottom="0.75" header="0.3" footer="0.3"/>\n<drawing r:id="rId2"/>\n'
            f'<legacyDrawing r:id="rId3"/>\n<mc:AlternateContent xmlns:mc="{MC}">'
            '<mc:Choice Requires="x14"><controls>\n'
            + _control(1025, "rId4", "Button 1", "[0]!Animate", BUTTON_CELLS)
            + _control(1026, "rId5", "Scroll Bar 2", "[0]!ResetAnimation", BAR_CELLS)
            + "</controls></mc:Choice></mc:AlternateContent>\n</worksheet>"),
        "xl/worksheets/_rels/sheet1.xml.rels": rels(
            ("rId2", "drawing", "../drawings/drawing1.xml"),
            ("rId3", "vmlDrawing", "../drawings/vmlDrawing1.vml"),
            ("rId4", "ctrlProp", "../ctrlProps/ctrlProp1.xml"),
            ("rId5", "ctrlProp", "../ctrlProps/ctrlProp2.xml")),
        "xl/drawings/drawing1.xml": (
            f'<xdr:wsDr xmlns:xdr="{XDR}" xmlns:a="{A}">\n'
            + _twin(1025, "Button 1", BUTTON_CELLS) + _twin(1026, "Scroll Bar 2", BAR_CELLS)
            + "</xdr:wsDr>"),
        "xl/drawings/vmlDrawing1.vml": (
            f'<xml xmlns:v="{V}" xmlns:o="{O}" xmlns:x="{X}">\n<o:shapelayout v:ext="edit">'
            '<o:idmap v:ext="edit" data="1"/></o:shapelayout>\n'
            '<v:shape id="Button_x0020_1" o:spid="_x0000_s1025" type="#_x0000_t201" o:button="t">'
            f'<x:ClientData ObjectType="Button"><x:Anchor>{anchor(BUTTON_CELLS)}</x:Anchor>'
            '<x:FmlaMacro>[0]!Animate</x:FmlaMacro></x:ClientData></v:shape>\n'
            '<v:shape id="_x0000_s1026" type="#_x0000_t201"><x:ClientData ObjectType="Scroll">'
            f'<x:Anchor>\n    {anchor(BAR_CELLS)}</x:Anchor>{bar}'
            '<x:FmlaMacro>[0]!ResetAnimation</x:FmlaMacro></x:ClientData></v:shape>\n'
            '<v:shape id="_x0000_s1027" type="#_x0000_t202"><x:ClientData ObjectType="Note">'
            '<x:Row>0</x:Row><x:Column>0</x:Column></x:ClientData></v:shape>\n</xml>'),
        "xl/ctrlProps/ctrlProp1.xml": f'<formControlPr xmlns="{X14}" objectType="Button" '
                                      'lockText="1"/>',
        # Excel leaves out min="0" and inc="1" (the defaults); the VML states them
        "xl/ctrlProps/ctrlProp2.xml": f'<formControlPr xmlns="{X14}" objectType="Scroll" dx="22" '
                                      'fmlaLink="$K$22" horiz="1" max="200" page="9" val="51"/>',
    }


def _book(parts: dict[str, str], suffix: str = ".xlsm") -> Book:
    return Book({k: v.encode() for k, v in parts.items()}, suffix)


def _replace(part: str, old: str, new: str):
    def mutate(parts):
        assert parts[part].count(old) == 1, (part, old)
        parts[part] = parts[part].replace(old, new)
    return mutate


def _drop_line(part: str, marker: str):
    def mutate(parts):
        lines = parts[part].split("\n")
        assert sum(marker in line for line in lines) == 1, (part, marker)
        parts[part] = "\n".join(line for line in lines if marker not in line)
    return mutate


SHEET, DRAWING, VML = "xl/worksheets/sheet1.xml", "xl/drawings/drawing1.xml", \
    "xl/drawings/vmlDrawing1.vml"


def _pagemargins_after_drawing(parts):
    margins = re.search(r"<pageMargins[^>]*/>\n", parts[SHEET]).group(0)
    parts[SHEET] = parts[SHEET].replace(margins, "").replace("<legacyDrawing",
                                                             margins + "<legacyDrawing")

BREAKS = {  # what is broken: (how, words the report must contain)
    "fmlaMacro on a ctrlProp": (_replace("xl/ctrlProps/ctrlProp2.xml", 'dx="22"',
                                         'dx="22" fmlaMacro="[0]!ResetAnimation"'),
                                ["xl/ctrlProps/ctrlProp2.xml", "fmlaMacro"]),
    "macro left off a controlPr": (_replace(SHEET, ' macro="[0]!ResetAnimation"', ""),
                                   ["'_x0000_s1026'", "controlPr macro=None"]),
    "macro left out of the VML": (_replace(VML, "<x:FmlaMacro>[0]!Animate</x:FmlaMacro>", ""),
                                  ["'Button_x0020_1'", "FmlaMacro"]),
    "a DrawingML copy deleted": (_drop_line(DRAWING, 'spid="_x0000_s1026"'),
                                 ["0 DrawingML copies with cNvPr id=1026", "mixed styles"]),
    "a copy on other cells": (_replace(DRAWING, "<xdr:col>7</xdr:col><xdr:colOff>247650",
                                       "<xdr:col>8</xdr:col><xdr:colOff>247650"),
                              ["(col, row) from/to", "'_x0000_s1026'"]),
    "a copy not hidden": (_replace(DRAWING, 'name="Scroll Bar 2" hidden="1"',
                                   'name="Scroll Bar 2"'), ["hidden=None"]),
    "a copy with the wrong spid": (_replace(DRAWING, 'spid="_x0000_s1025"',
                                            'spid="_x0000_s1099"'), ["compatExt spid"]),
    "a copy without its Fallback": (_replace(DRAWING, "</mc:Choice><mc:Fallback/>"
                                             "</mc:AlternateContent>\n</xdr:wsDr>",
                                             "</mc:Choice></mc:AlternateContent>\n</xdr:wsDr>"),
                                    ["mc:Fallback"]),
    "a copy requiring an undeclared prefix": (
        _replace(DRAWING, f'<mc:Choice xmlns:a14="{A14}" Requires="a14"><xdr:twoCellAnchor>'
                          '<xdr:from><xdr:col>7',
                 f'<mc:Choice xmlns:a14="{A14}" Requires="a15"><xdr:twoCellAnchor>'
                 '<xdr:from><xdr:col>7'), ["Requires='a15'"]),
    "the button kept VML-only (mixed styles)": (
        _drop_line(SHEET, 'shapeId="1025"'), ["0 <control shapeId=1025> entries", "mixed styles"]),
    "a button ctrlProp without lockText": (_replace("xl/ctrlProps/ctrlProp1.xml",
                                                    ' lockText="1"', ""), ["lockText=None"]),
    "a ctrlProp max unlike the VML's": (_replace("xl/ctrlProps/ctrlProp2.xml", 'max="200"',
                                                 'max="201"'), ["max='201'"]),
    "a raw space in a VML id": (_replace(VML, 'id="Button_x0020_1"', 'id="Button 1"'),
                                ["id='Button 1'"]),
    "a non-ASCII VML id": (_replace(VML, 'id="_x0000_s1026"', 'id="θ_bar" o:spid="_x0000_s1026"'),
                           ["id='θ_bar'"]),
    "a shape outside its idmap block": (_replace(VML, 'data="1"', 'data="2"'),
                                        ["outside the o:idmap"]),
    "a control without a name": (_replace(SHEET, 'name="Scroll Bar 2"', 'name=""'),
                                 ["has no name"]),
    "pageMargins after drawing": (_pagemargins_after_drawing, ["<pageMargins> after <drawing>"]),
    "legacyDrawing before drawing": (_replace(SHEET, '<drawing r:id="rId2"/>\n<legacyDrawing '
                                              'r:id="rId3"/>', '<legacyDrawing r:id="rId3"/>\n'
                                              '<drawing r:id="rId2"/>'),
                                     ["<drawing> after <legacyDrawing>"]),
    "x14 not declared for Requires": (_replace(SHEET, f' xmlns:x14="{X14}"', ""),
                                      ["Requires='x14'", "not declared"]),
    "offsets not in EMU": (_replace(SHEET, "<xdr:colOff>247650</xdr:colOff>",
                                    "<xdr:colOff>26</xdr:colOff>"), ["x14 anchor"]),
}


def test_the_checks_accept_excels_own_form():
    """A package written as Excel writes one (button, scroll bar and comment on one sheet, each
    control with its macro, <control>, ctrlProp and DrawingML copy) gives no problem: the checks
    ask for nothing Excel itself does not do."""
    book = _book(excel_form_package())
    assert [c.kind for c in read_sheet(book, "Sheet1").controls] == ["Button", "Scroll"]
    assert all_problems(book) == []


@pytest.mark.parametrize("what", BREAKS)
def test_the_checks_report_each_drift_from_excels_form(what):
    """Each way of breaking Excel's form, one at a time, is reported by name."""
    parts = excel_form_package()
    mutate, words = BREAKS[what]
    mutate(parts)
    problems = all_problems(_book(parts))
    report = "\n".join(problems)
    assert problems and all(w in report for w in words), report


def test_a_macro_where_the_build_has_none_is_reported():
    """The same package read as a .xlsx (no macros wanted): every macro is reported, in the VML
    and on <controlPr>, for both controls."""
    problems = all_problems(_book(excel_form_package(), ".xlsx"))
    assert sum("VML <x:FmlaMacro>" in p for p in problems) == 2, problems
    assert sum("<controlPr macro=" in p for p in problems) == 2, problems


def test_a_macro_put_back_on_a_built_ctrl_prop_is_reported(books):
    """On a copy of the built .xlsx, an fmlaMacro added to one ctrlProp part is reported with
    that part's name, by the sheet check and by the package-wide one."""
    book = books["default.xlsx"]
    sheet = read_sheet(book, "TimeState")
    part = sheet.ctrl_props()[0]
    before = set(all_problems(book))
    raw = book.parts[part].decode()
    broken = Book({**book.parts, part: raw.replace("<formControlPr ", '<formControlPr '
                                                   'fmlaMacro="[0]!X" ', 1).encode()}, ".xlsx")
    new = [p for p in all_problems(broken) if p not in before]
    assert sum(p.startswith(f"{part}: <formControlPr> has fmlaMacro=") for p in new) == 2, new
