"""Makes the dashboard's font: egui's Ubuntu Light cut to the scripts a theatre's names are
written in, without its hinting instructions (egui's renderer hints the outlines itself).

    python subset_font.py Ubuntu-Light.ttf UbuntuLight-derivative-Kehastus.ttf

Run by `cargo xtask font` (fontTools pinned in tests/python/requirements.txt); a test makes the
font again and fails unless the bytes are those committed. See README.md here.
"""

import sys

from fontTools import subset
from fontTools.ttLib import TTFont

# Latin (ASCII, Latin-1, Extended A and B, IPA and spacing accents, combining accents for names
# typed decomposed, Latin Extended Additional), Greek and Cyrillic, punctuation, currency,
# letter-like symbols, arrows, mathematical operators, and the shapes the font has.
UNICODES = [
    *range(0x0020, 0x007F),
    *range(0x00A0, 0x0370),
    *range(0x0370, 0x0400),
    *range(0x0400, 0x0530),
    *range(0x1E00, 0x1F00),
    *range(0x2000, 0x2070),
    *range(0x20A0, 0x20D0),
    *range(0x2100, 0x2150),
    *range(0x2190, 0x2200),
    *range(0x2200, 0x2300),
    *range(0x25A0, 0x2600),
]

# The Ubuntu Font Licence 1.0, 2(c): a modified version keeps the name and adds "derivative X".
FAMILY = "Ubuntu Light derivative Kehastus"
# And 1: every copy carries the licence, here in the font's own name table (the copy inside the
# dashboard's bundle has no file beside it).
LICENCE = (
    "This Font Software is licensed under the Ubuntu Font Licence, Version 1.0. "
    "It is a modified version of Ubuntu Light (Copyright 2011 Canonical Ltd.): a subset made "
    "for Kehastus with fontTools."
)
LICENCE_URL = "https://ubuntu.com/legal/font-licence"


def main(source: str, target: str) -> None:
    options = subset.Options()
    options.layout_features = ["*"]
    options.hinting = False
    options.drop_tables += ["hdmx", "VDMX"]
    options.glyph_names = False
    options.name_IDs = ["*"]
    options.name_languages = ["*"]
    font = TTFont(source, recalcTimestamp=False)
    subsetter = subset.Subsetter(options)
    subsetter.populate(unicodes=UNICODES)
    subsetter.subset(font)
    names = font["name"]
    for record in names.names:
        if record.nameID in (1, 4, 16):
            record.string = FAMILY
        elif record.nameID == 6:
            record.string = FAMILY.replace(" ", "")
        elif record.nameID == 3:
            record.string = FAMILY + ": " + str(record)
    for platform, encoding, language in {(r.platformID, r.platEncID, r.langID) for r in names.names}:
        names.setName(LICENCE, 13, platform, encoding, language)
        names.setName(LICENCE_URL, 14, platform, encoding, language)
    font.save(target, reorderTables=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
