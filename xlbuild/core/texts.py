"""The texts a workbook shows, by name, in its language: templates/lang/<code>.toml.
No sentence a student reads is written in the code; the cells the texts go to are the layout's
([<sheet>.texts], [<sheet>.notes]), the symbols beside them ([<sheet>.labels]) the same in every
language."""
from __future__ import annotations

import functools
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass

from .errors import LanguageError
from .strangers import shown
from .templates import TEMPLATES

LANGS = ("en", "pt", "es", "fr", "de")  # English first: the default, and the keys' reference
LANG_DIR = TEMPLATES / "lang"


@dataclass(frozen=True)
class TaskText:
    """What the Tasks sheet says of one task."""

    title: str
    what: str
    hint: str
    check: str


@dataclass(frozen=True)
class Texts:
    """One language's texts: ``texts["charts"]["time"]``, a task's by ``texts.task("U")``."""

    lang: str
    sections: Mapping[str, Mapping]

    def __getitem__(self, section: str) -> Mapping[str, str]:
        return self.sections[section]

    def regime(self, regime) -> str:
        """The words of a model.Regime."""
        return self.sections["regime"][regime.value]

    def warning(self, problem) -> str:
        """The words of a model.Sampling problem."""
        return self.sections["warning"][problem.value]

    def task(self, name: str) -> TaskText:
        t = self.sections["tasks"][name]
        return TaskText(t["title"], t["what"], t["hint"], t["check"])

    def cell_texts(self, sheet_key: str, layout) -> dict[str, str]:
        """Cell -> text of a sheet's words (`layout` is its layout.SheetLayout): each name of
        its [<sheet>.texts] with this language's text for it, a list of cells each."""
        words = self.sections[sheet_key]
        out = {}
        for name, cells in layout.texts.items():
            for cell in [cells] if isinstance(cells, str) else cells:
                out[cell] = words[name]
        return out

    def notes(self, sheet_key: str, layout) -> dict[str, str]:
        """Cell -> text of a sheet's italic notes ([<sheet>.notes]), placeholders unfilled."""
        words = self.sections[sheet_key]
        return {cell: words[name] for name, cell in layout.notes.items()}


def check_lang(code: str, option: str = "--lang") -> str:
    """The language `code` names ('pt', ' PT ' too), else a LanguageError naming `option` and
    the codes xlbuild speaks."""
    if code.strip().lower() not in LANGS:
        raise LanguageError(f"{option} must be one of {', '.join(LANGS)}; got {shown(code)}")
    return code.strip().lower()


def load(lang: str = "en") -> Texts:
    """The texts of language `lang` (one of LANGS, in any case: check_lang's)."""
    return _load(check_lang(lang))


@functools.cache
def _load(lang: str) -> Texts:
    with open(LANG_DIR / f"{lang}.toml", "rb") as f:
        return Texts(lang, tomllib.load(f))


EN = load("en")
