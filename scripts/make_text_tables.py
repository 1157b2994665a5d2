#!/usr/bin/env python3
"""Writes pcl_spnerf/src/clip/text_tables.inc, the Unicode and encoding tables of the CLIP
tokenizer's text cleaning (src/clip/text_clean.cpp: ftfy.fix_text's default fixes, Python's
html.unescape, str.lower(), open_clip's whitespace cleaning), from Python's own standard library,
offline:

  * unicodedata (must be Unicode 14.0.0, the version of the Python 3.11 that made the tokenizer
    fixtures): canonical combining classes, canonical decompositions (one level) and the primary
    composites of NFC; the NFKC forms of U+FF01..U+FFEF (ftfy's fix_character_width);
    the one-to-one lower-case mappings of str.lower();
  * codecs: the upper halves of the 10 single-byte encodings ftfy re-decodes mojibake from, in
    its order (latin-1, sloppy-windows-1252/1251/1250/1253/1254/1257, iso-8859-2, macroman,
    cp437); "sloppy" = the Windows code page with its unassigned bytes kept as Latin-1 and byte
    0x1A standing for U+FFFD;
  * html.entities.html5: every named reference html.unescape knows, and ftfy's own table (the
    names with ';' plus upper-case variants of lower-case names that html.unescape leaves alone);
  * ftfy's mojibake heuristic (badness.is_bad) as one RE2 pattern: its character categories are
    listed below by Unicode name, and its rules as sequences of those categories.

  python3 scripts/make_text_tables.py [OUT]   (default pcl_spnerf/src/clip/text_tables.inc)

Exit status 77 (and nothing written) when unicodedata is not 14.0.0.
"""
import html
import html.entities
import os
import sys
import unicodedata

UNICODE_VERSION = "14.0.0"

# ---------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------


def N(name):
    return ord(unicodedata.lookup(name))


def cstr(s):
    """A C++ string literal of the UTF-8 bytes of s (octal escapes: never run into the next char)."""
    out = '"'
    for b in s.encode("utf-8"):
        c = chr(b)
        if c == '"' or c == "\\":
            out += "\\" + c
        elif 0x20 <= b < 0x7F and c != "?":
            out += c
        else:
            out += "\\%03o" % b
    return out + '"'


def runs(cps):
    """Sorted code points -> [(first, last)] ranges."""
    cps = sorted(set(cps))
    out = []
    for c in cps:
        if out and out[-1][1] == c - 1:
            out[-1][1] = c
        else:
            out.append([c, c])
    return out


def emit_rows(lines, rows, per_line):
    for i in range(0, len(rows), per_line):
        lines.append("    " + " ".join(rows[i:i + per_line]))


# ---------------------------------------------------------------------------------------------
# ftfy's mojibake heuristic: character categories (ftfy 6.3 badness.MOJIBAKE_CATEGORIES, by
# Unicode name) and the rule sequences over them
# ---------------------------------------------------------------------------------------------

LATIN_CAP = "LATIN CAPITAL LETTER "
LATIN_SMALL = "LATIN SMALL LETTER "
CATS = {
    "common": [N(n) for n in ("NO-BREAK SPACE", "SOFT HYPHEN", "MIDDLE DOT", "ACUTE ACCENT", "EN DASH", "EM DASH",
                              "HORIZONTAL BAR", "HORIZONTAL ELLIPSIS", "RIGHT SINGLE QUOTATION MARK")],
    "c1": list(range(0x80, 0xA0)),
    "bad": [N(n) for n in ("BROKEN BAR", "CURRENCY SIGN", "DIAERESIS", "NOT SIGN", "MACRON", "CEDILLA",
                           "LATIN SMALL LETTER F WITH HOOK", "MODIFIER LETTER CIRCUMFLEX ACCENT", "CARON", "BREVE",
                           "OGONEK", "SMALL TILDE", "DAGGER", "DOUBLE DAGGER", "PER MILLE SIGN", "REVERSED NOT SIGN",
                           "LOZENGE", "REPLACEMENT CHARACTER", "FEMININE ORDINAL INDICATOR",
                           "MASCULINE ORDINAL INDICATOR")],
    "law": [N("PILCROW SIGN"), N("SECTION SIGN")],
    "currency": [N(n) for n in ("CENT SIGN", "POUND SIGN", "YEN SIGN", "PESETA SIGN", "EURO SIGN")],
    "start_punctuation": [N(n) for n in (
        "INVERTED EXCLAMATION MARK", "LEFT-POINTING DOUBLE ANGLE QUOTATION MARK", "INVERTED QUESTION MARK",
        "COPYRIGHT SIGN", "GREEK TONOS", "GREEK DIALYTIKA TONOS", "LEFT SINGLE QUOTATION MARK",
        "SINGLE LOW-9 QUOTATION MARK", "LEFT DOUBLE QUOTATION MARK", "DOUBLE LOW-9 QUOTATION MARK", "BULLET",
        "SINGLE LEFT-POINTING ANGLE QUOTATION MARK")] + [0xF8FF],
    "end_punctuation": [N(n) for n in (
        "REGISTERED SIGN", "RIGHT-POINTING DOUBLE ANGLE QUOTATION MARK", "DOUBLE ACUTE ACCENT",
        "RIGHT DOUBLE QUOTATION MARK", "SINGLE RIGHT-POINTING ANGLE QUOTATION MARK", "TRADE MARK SIGN")],
    "numeric": [N(n) for n in (
        "SUPERSCRIPT TWO", "SUPERSCRIPT THREE", "SUPERSCRIPT ONE", "PLUS-MINUS SIGN", "VULGAR FRACTION ONE QUARTER",
        "VULGAR FRACTION ONE HALF", "VULGAR FRACTION THREE QUARTERS", "MULTIPLICATION SIGN", "MICRO SIGN",
        "DIVISION SIGN", "FRACTION SLASH", "PARTIAL DIFFERENTIAL", "INCREMENT", "N-ARY PRODUCT", "N-ARY SUMMATION",
        "SQUARE ROOT", "INFINITY", "INTERSECTION", "INTEGRAL", "ALMOST EQUAL TO", "NOT EQUAL TO", "IDENTICAL TO",
        "LESS-THAN OR EQUAL TO", "GREATER-THAN OR EQUAL TO", "NUMERO SIGN")],
    "kaomoji": list(range(0xD2, 0xD7)) + list(range(0xD9, 0xDD)) + list(range(0xF2, 0xF7)) + list(range(0xF8, 0xFD))
    + [N(LATIN_CAP + n) for n in ("O WITH DOUBLE ACUTE", "O WITH MACRON", "U WITH MACRON", "U WITH OGONEK")]
    + [N("DEGREE SIGN")],
    "upper_accented": list(range(0xC0, 0xD2))
    + [N(LATIN_CAP + n) for n in (
        "O WITH STROKE", "U WITH DIAERESIS", "Y WITH ACUTE", "A WITH BREVE", "A WITH MACRON", "A WITH OGONEK",
        "C WITH ACUTE", "C WITH CARON", "D WITH CARON", "D WITH STROKE", "E WITH OGONEK", "E WITH CARON",
        "E WITH MACRON", "E WITH DOT ABOVE", "G WITH BREVE", "G WITH CEDILLA", "I WITH DOT ABOVE", "I WITH MACRON",
        "K WITH CEDILLA", "L WITH ACUTE", "L WITH CARON", "L WITH STROKE", "L WITH CEDILLA", "N WITH ACUTE",
        "N WITH CARON", "N WITH CEDILLA")]
    + [N("LATIN CAPITAL LIGATURE OE")]
    + [N(LATIN_CAP + n) for n in (
        "R WITH CARON", "S WITH ACUTE", "S WITH CEDILLA", "S WITH CARON", "T WITH CEDILLA", "T WITH CARON",
        "U WITH RING ABOVE", "U WITH DOUBLE ACUTE", "Y WITH DIAERESIS", "Z WITH ACUTE", "Z WITH DOT ABOVE",
        "Z WITH CARON")]
    + [N("CYRILLIC CAPITAL LETTER GHE WITH UPTURN")],
    "lower_accented": [N("LATIN SMALL LETTER SHARP S")] + list(range(0xE0, 0xF2))
    + [N(LATIN_SMALL + n) for n in (
        "A WITH BREVE", "A WITH OGONEK", "A WITH MACRON", "C WITH ACUTE", "C WITH CARON", "D WITH CARON",
        "D WITH STROKE", "E WITH OGONEK", "E WITH CARON", "E WITH MACRON", "E WITH DOT ABOVE", "G WITH BREVE",
        "G WITH CEDILLA", "I WITH OGONEK", "I WITH MACRON", "K WITH CEDILLA", "L WITH ACUTE", "L WITH CARON",
        "L WITH STROKE", "L WITH CEDILLA")]
    + [N("LATIN SMALL LIGATURE OE")]
    + [N(LATIN_SMALL + n) for n in (
        "R WITH ACUTE", "S WITH ACUTE", "S WITH CEDILLA", "S WITH CARON", "T WITH CARON", "U WITH DIAERESIS",
        "Z WITH ACUTE", "Z WITH DOT ABOVE", "Z WITH CARON")]
    + [N("CYRILLIC SMALL LETTER GHE WITH UPTURN"), N("LATIN SMALL LIGATURE FI"), N("LATIN SMALL LIGATURE FL")],
    "upper_common": [N("LATIN CAPITAL LETTER THORN")]
    + list(range(N("GREEK CAPITAL LETTER ALPHA"), N("GREEK CAPITAL LETTER OMEGA") + 1))
    + [N("GREEK CAPITAL LETTER " + n) for n in (
        "ALPHA WITH TONOS", "EPSILON WITH TONOS", "ETA WITH TONOS", "IOTA WITH TONOS", "OMICRON WITH TONOS",
        "UPSILON WITH TONOS", "OMEGA WITH TONOS", "IOTA WITH DIALYTIKA", "UPSILON WITH DIALYTIKA")]
    + list(range(N("CYRILLIC CAPITAL LETTER IO"), N("CYRILLIC CAPITAL LETTER YA") + 1)),
    "lower_common": list(range(N("GREEK SMALL LETTER ALPHA"), N("GREEK SMALL LETTER OMEGA") + 1))
    + [N("GREEK SMALL LETTER " + n) for n in (
        "ALPHA WITH TONOS", "EPSILON WITH TONOS", "ETA WITH TONOS", "IOTA WITH TONOS",
        "UPSILON WITH DIALYTIKA AND TONOS")]
    + list(range(N("CYRILLIC SMALL LETTER A"), N("CYRILLIC SMALL LETTER DZHE") + 1)),
    "box": [ord(c) for c in "\u2502\u250c\u2510\u2518\u251c\u2524\u252c\u253c"]
    + list(range(N("BOX DRAWINGS DOUBLE HORIZONTAL"), N("BOX DRAWINGS DOUBLE VERTICAL AND HORIZONTAL") + 1))
    + [ord(c) for c in "\u2580\u2584\u2588\u258c\u2590\u2591\u2592\u2593"],
}


def cls(*parts):
    """A character class: category names and literal strings of characters."""
    cps = []
    for p in parts:
        if p in CATS:
            cps += CATS[p]
        else:
            cps += [ord(c) for c in p]
    return ("class", cps)


S = ("raw", r"[\t\n\x0b\x0c\r\x1c-\x1f \x{85}\x{A0}\x{1680}\x{2000}-\x{200A}\x{2028}\x{2029}\x{202F}\x{205F}\x{3000}]")
W = ("raw", r"[\p{L}\p{N}_]")  # Python's str \w: alphanumeric (letters, numbers) or '_'
AZ = ("raw", "[a-zA-Z]")
az = ("raw", "[a-z]")
ALL_PUNCT = ("bad", "lower_accented", "upper_accented", "box", "start_punctuation", "end_punctuation", "currency",
             "numeric", "law")
ARABIC_2ND = cls("common", "currency", "bad", "numeric", "start_punctuation",
                 "\u0178\u0160\u00ae\u00b0\u00b5\u00bb")
RULES = [
    [cls("c1")],
    [cls(*ALL_PUNCT), cls("bad")],
    [AZ, cls("lower_common", "upper_common"), cls("bad")],
    [cls("bad"), cls(*ALL_PUNCT[1:])],
    [cls("lower_accented", "lower_common", "box", "end_punctuation", "currency", "numeric"), cls("upper_accented")],
    [cls("box", "end_punctuation", "currency", "numeric"), cls("lower_accented")],
    [cls("lower_accented", "box", "end_punctuation"), cls("currency")],
    [S, cls("upper_accented"), cls("currency")],
    [cls("upper_accented", "box"), cls("numeric", "law")],
    [cls("lower_accented", "upper_accented", "box", "currency", "end_punctuation"), cls("start_punctuation"),
     cls("numeric")],
    [cls("lower_accented", "upper_accented", "currency", "numeric", "box", "law"), cls("end_punctuation"),
     cls("start_punctuation")],
    [cls("currency", "numeric", "box"), cls("start_punctuation")],
    [az, cls("upper_accented"), cls("start_punctuation", "currency")],
    [cls("box"), cls("kaomoji")],
    [cls("lower_accented", "upper_accented", "currency", "numeric", "start_punctuation", "end_punctuation", "law"),
     cls("box")],
    [cls("box"), cls("end_punctuation")],
    [cls("lower_accented", "upper_accented"), cls("start_punctuation", "end_punctuation"), W],
    # the ligature oe not followed by an unaccented Latin letter
    [cls("\u0152\u0153"), ("raw", "[^A-Za-z]")],
    # degree sign after a capital accented letter
    [cls("upper_accented"), cls("\u00b0")],
    # common Windows-1252 two-character mojibake
    [cls("\u00c2\u00c3\u00ce\u00d0"),
     cls("\u20ac\u0153\u0160\u0161\u00a2\u00a3\u0178\u017e\u00a0\u00ad\u00ae\u00a9\u00b0\u00b7\u00bb",
         "start_punctuation", "end_punctuation", "\u2013\u2014\u00b4")],
    [cls("\u00d7"), cls("\u00b2\u00b3")],
    # Windows-1252 mojibake of Arabic: four characters
    [cls("\u00d8\u00d9"), ARABIC_2ND, cls("\u00d8\u00d9"), ARABIC_2ND],
    # Windows-1252 mojibake starting 3-byte sequences of South Asian scripts
    [cls("\u00e0"), cls("\u00b2\u00b5\u00b9\u00bc\u00bd\u00be")],
    # MacRoman mojibake
    [cls("\u221a"), cls("\u00b1\u2202\u2020\u2260\u00ae\u2122\u00b4\u2264\u2265\u00a5\u00b5\u00f8")],
    [cls("\u2248"), cls("\u00b0\u00a2")],
    [cls("\u201a"), cls("\u00c4"), cls("\u00ec\u00ee\u00ef\u00f2\u00f4\u00fa\u00f9\u00fb\u2020\u00b0\u00a2\u03c0")],
    [cls("\u201a"), cls("\u00e2\u00f3"), cls("\u00e0\u00e4\u00b0\u00ea")],
    # Windows-1251 mojibake of the U+2000 range
    [cls("\u0432"), cls("\u0402")],
    # Windows-1251 mojibake of Latin-1 and Cyrillic: three characters
    [cls("\u0412\u0413\u0420\u0421"),
     cls("c1", "bad", "start_punctuation", "end_punctuation", "currency", "\u00b0\u00b5"),
     cls("\u0412\u0413\u0420\u0421")],
    # Windows-1251 on top of Latin-1 mojibake of Windows-1252 characters, near a Latin letter
    [cls("\u0413"), cls("\u045e"), cls("\u0412"), cls("\u0402"), cls("\u0412"), ("raw", "."), ("raw", "[A-Za-z ]")],
    # Windows-1252 encodings of a-grave, a-acute and NBSP
    [cls("\u00c3"), cls("\u00a0\u00a1")],
    [az, ("raw", S[1] + "?"), cls("\u00c3\u00c2"), cls(" ")],
    [("raw", "^"), cls("\u00c3\u00c2"), cls(" ")],
    # A-circumflex encoding the same common character
    [cls("abcdefghijklmnopqrstuvwxyz.,?!", "end_punctuation"), cls("\u00c2"),
     cls(" ", "start_punctuation", "end_punctuation")],
    # Windows-1253 mojibake of the U+2000 range
    [cls("\u03b2"), cls("\u20ac"), cls("\u2122\u00a0\u0386\u00ad\u00ae\u00b0")],
    # Windows-1253 mojibake of Latin-1 and Greek: three characters
    [cls("\u0392\u0393\u039e\u039f"), cls("c1", "bad", "start_punctuation", "end_punctuation", "currency", "\u00b0"),
     cls("\u0392\u0393\u039e\u039f")],
    # Windows-1257 mojibake of the U+2000 range
    [cls("\u0101"), cls("\u20ac")],
]


def re2_class(cps):
    parts = []
    for a, b in runs(cps):
        def esc(c):
            if (0x30 <= c <= 0x39) or (0x41 <= c <= 0x5A) or (0x61 <= c <= 0x7A):
                return chr(c)
            return "\\x{%X}" % c
        parts.append(esc(a) if a == b else esc(a) + "-" + esc(b))
    return "[" + "".join(parts) + "]"


def badness_pattern():
    alts = []
    for rule in RULES:
        alts.append("".join(re2_class(x[1]) if x[0] == "class" else x[1] for x in rule))
    return "|".join(alts)


# ---------------------------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------------------------

ENCODINGS = [  # (ftfy name, Python codec, sloppy)
    ("latin-1", "latin-1", False),
    ("sloppy-windows-1252", "cp1252", True),
    ("sloppy-windows-1251", "cp1251", True),
    ("sloppy-windows-1250", "cp1250", True),
    ("sloppy-windows-1253", "cp1253", True),
    ("sloppy-windows-1254", "cp1254", True),
    ("sloppy-windows-1257", "cp1257", True),
    ("iso-8859-2", "iso8859_2", False),
    ("macroman", "mac_roman", False),
    ("cp437", "cp437", False),
]


def main():
    if unicodedata.unidata_version != UNICODE_VERSION:
        sys.stderr.write("make_text_tables.py: unicodedata is %s, the tables are made from %s (Python 3.11)\n"
                         % (unicodedata.unidata_version, UNICODE_VERSION))
        sys.exit(77)
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "pcl_spnerf", "src",
                                                             "clip", "text_tables.inc")
    L = ["// Generated by scripts/make_text_tables.py from Python %s's unicodedata (Unicode %s), codecs and"
         % (sys.version.split()[0].rsplit(".", 1)[0], UNICODE_VERSION),
         "// html.entities. Do not edit: rerun the script (tests/tools/generated_data_check.sh checks it).", ""]

    # NFC
    ccc = []
    cur = None
    for cp in range(0x110000):
        c = unicodedata.combining(chr(cp))
        if cur and cur[2] == c and cur[1] == cp - 1 and c:
            cur[1] = cp
        elif c:
            cur = [cp, cp, c]
            ccc.append(cur)
    L.append("/// Canonical combining classes != 0: {first, last, class}, sorted.")
    L.append("const CombiningRun kCombining[] = {")
    emit_rows(L, ["{0x%X, 0x%X, %d}," % tuple(r) for r in ccc], 6)
    L.append("};")
    decomp, compose = [], []
    for cp in range(0x110000):
        if 0xAC00 <= cp <= 0xD7A3:
            continue  # Hangul syllables: algorithmic
        d = unicodedata.decomposition(chr(cp))
        if not d or d.startswith("<"):
            continue
        parts = [int(x, 16) for x in d.split()]
        assert len(parts) in (1, 2)
        decomp.append((cp, parts[0], parts[1] if len(parts) == 2 else 0))
        if len(parts) == 2 and unicodedata.normalize("NFC", chr(parts[0]) + chr(parts[1])) == chr(cp):
            compose.append((parts[0], parts[1], cp))
    compose.sort()
    L.append("/// Canonical decompositions, one level: {code point, first, second (0: a singleton)}, sorted.")
    L.append("const Decomposition kDecompositions[] = {")
    emit_rows(L, ["{0x%X, 0x%X, 0x%X}," % d for d in decomp], 5)
    L.append("};")
    L.append("/// Primary composites (NFC): {first, second, composite}, sorted by (first, second).")
    L.append("const Composition kCompositions[] = {")
    emit_rows(L, ["{0x%X, 0x%X, 0x%X}," % c for c in compose], 5)
    L.append("};")

    # ftfy's fix_character_width: U+3000 -> space, U+FF01..U+FFEF -> NFKC
    width = [(0x3000, [0x20])]
    for cp in range(0xFF01, 0xFFF0):
        n = unicodedata.normalize("NFKC", chr(cp))
        if n != chr(cp):
            assert len(n) <= 2
            width.append((cp, [ord(x) for x in n]))
    L.append("/// ftfy's width map: {code point, replacement, second replacement code point or 0}.")
    L.append("const WidthMapping kWidth[] = {")
    emit_rows(L, ["{0x%X, 0x%X, 0x%X}," % (cp, r[0], r[1] if len(r) > 1 else 0) for cp, r in width], 5)
    L.append("};")

    # str.lower(), the one-to-one part (U+0130 -> i + U+0307 is in the code; final sigma is not)
    lower = []
    for cp in range(0x110000):
        if 0xD800 <= cp < 0xE000:
            continue
        l = chr(cp).lower()
        if l != chr(cp):
            if len(l) == 1:
                lower.append((cp, ord(l)))
            else:
                assert cp == 0x130 and l == "i\u0307", (hex(cp), l)
    L.append("/// str.lower(), one-to-one mappings: {code point, lower case}, sorted.")
    L.append("const CaseMapping kLower[] = {")
    emit_rows(L, ["{0x%X, 0x%X}," % m for m in lower], 6)
    L.append("};")

    # single-byte encodings
    L.append("/// ftfy's single-byte encodings, in the order it tries them: bytes 0x80..0xFF (the lower half")
    L.append("/// is ASCII in all of them); sloppy: byte 0x1A stands for U+FFFD.")
    L.append("const SingleByteEncoding kEncodings[] = {")
    for name, codec, sloppy in ENCODINGS:
        assert bytes(range(128)).decode(codec) == "".join(map(chr, range(128)))
        hi = bytes(range(0x80, 0x100))
        chars = hi.decode(codec, errors="replace")
        if sloppy:
            chars = "".join(c if c != "\ufffd" else chr(0x80 + i) for i, c in enumerate(chars))
        else:
            assert "\ufffd" not in chars
        L.append("    {\"%s\", %s, {" % (name, "true" if sloppy else "false"))
        emit_rows(L, ["0x%X," % ord(c) for c in chars], 16)
        L.append("    }},")
    L.append("};")

    # HTML entities: Python's html5 table, and ftfy's
    h5 = html.entities.html5
    L.append("/// html.entities.html5: {name as html.unescape matches it (with or without ';'), value}, sorted.")
    L.append("const Entity kHtml5Entities[] = {")
    emit_rows(L, ["{%s, %s}," % (cstr(k), cstr(v)) for k, v in sorted(h5.items())], 4)
    L.append("};")
    ftfy = {}
    for name, char in h5.items():
        if name.endswith(";"):
            ftfy["&" + name] = char
            if name == name.lower():
                upper = "&" + name.upper()
                if html.unescape(upper) == upper:
                    ftfy[upper] = char.upper()
    extra = sorted((k[1:], v) for k, v in ftfy.items() if not (k[1:] in h5 and h5[k[1:]] == v))
    assert all(k.endswith(";") for k, _ in extra)
    L.append("/// ftfy's entity table = the names of kHtml5Entities that end in ';' plus these upper-case")
    L.append("/// variants of lower-case names (values upper-cased), sorted.")
    L.append("const Entity kFtfyUpperEntities[] = {")
    emit_rows(L, ["{%s, %s}," % (cstr(k), cstr(v)) for k, v in extra], 4)
    L.append("};")

    # ftfy's UTF-8 clues (chardata.UTF8_CLUES): what bytes 0xC2-0xDF, 0xE0-0xEF, 0xF0 / 0xF3 and
    # 0x80-0xBF decode to in the Latin-1-like encodings latin-1 and windows-1252/1251/1250/1253/
    # 1254/1257 (strict codecs: unassigned bytes give nothing); a continuation may also be a space
    # (standing for 0xA0); the strict continuations leave out the space, dashes, quotation marks,
    # the bullet and the ellipsis.
    safe = ["latin-1", "cp1252", "cp1251", "cp1250", "cp1253", "cp1254", "cp1257"]

    def decoded(byte_values):
        cps = set()
        for codec in safe:
            for b in byte_values:
                try:
                    cps.add(ord(bytes([b]).decode(codec)))
                except UnicodeDecodeError:
                    pass
        return cps

    cont = decoded(range(0x80, 0xC0)) | set(range(0x80, 0xC0)) | {0x20}
    not_strict = {0x20} | {N(n) for n in (
        "EN DASH", "EM DASH", "HORIZONTAL BAR", "LEFT SINGLE QUOTATION MARK", "RIGHT SINGLE QUOTATION MARK",
        "SINGLE LOW-9 QUOTATION MARK", "LEFT DOUBLE QUOTATION MARK", "RIGHT DOUBLE QUOTATION MARK",
        "DOUBLE LOW-9 QUOTATION MARK", "BULLET", "HORIZONTAL ELLIPSIS")}
    clues = [("kUtf8FirstOf2", decoded(range(0xC2, 0xE0)), "lead bytes 0xC2-0xDF"),
             ("kUtf8FirstOf3", decoded(range(0xE0, 0xF0)), "lead bytes 0xE0-0xEF"),
             ("kUtf8FirstOf4", decoded([0xF0, 0xF3]), "lead bytes 0xF0, 0xF3"),
             ("kUtf8Continuation", cont, "continuation bytes 0x80-0xBF, or a space"),
             ("kUtf8ContinuationStrict", cont - not_strict, "continuations that rarely stand for themselves")]
    for name, cps, what in clues:
        L.append("/// ftfy's UTF-8 clue: characters that are %s in a Latin-1-like encoding." % what)
        L.append("const char32_t %s[] = {" % name)
        emit_rows(L, ["0x%X," % c for c in sorted(cps)], 12)
        L.append("};")

    # the heuristic
    L.append("/// ftfy's badness.is_bad as an RE2 pattern (a match anywhere = the text looks like mojibake).")
    pat = badness_pattern()
    L.append("const char kBadnessPattern[] =")
    for i in range(0, len(pat), 100):
        L.append("    " + cstr(pat[i:i + 100]))
    L.append("    ;")
    with open(out, "w") as f:
        f.write("\n".join(L) + "\n")


if __name__ == "__main__":
    main()
