#!/usr/bin/env python3
"""Reference outputs of Python's own text functions for tests/test_clip_tokenizer.cpp: NFC
(unicodedata.normalize), str.lower() and html.unescape on inputs that exercise their rules, so the
C++ ports are checked against Python itself rather than against values they produced.

Writes tests/data/text_reference_cases.json:
  nfc:      every character with a canonical decomposition, decomposed (NFD) and all in one
            string, then 300 seeded random sequences of bases, combining marks (several classes,
            blocked and unblocked) and Hangul jamo -> NFC;
  lower:    every character that str.lower() changes, each followed by 'a' (so no final sigma);
  unescape: every 10th named reference of html.entities.html5 (with and without ';', glued to
            letters), numeric references at the edges of the valid range, longest-prefix cases.

  python3 tests/tools/text_reference_cases.py [OUT.json]
Exit status 77 (nothing written) when unicodedata is not 14.0.0.
"""
import html
import html.entities
import json
import os
import random
import sys
import unicodedata

if unicodedata.unidata_version != "14.0.0":
    sys.stderr.write("text_reference_cases.py: unicodedata %s, the cases are made with 14.0.0\n"
                     % unicodedata.unidata_version)
    sys.exit(77)

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "data",
                                                         "text_reference_cases.json")
decomposable = [chr(c) for c in range(0x110000) if not 0xD800 <= c < 0xE000
                and unicodedata.decomposition(chr(c)) and not unicodedata.decomposition(chr(c)).startswith("<")]
nfd_all = unicodedata.normalize("NFD", "".join(decomposable))
rng = random.Random(25)
bases = list("aeiouAEOUcnsyz") + ["\u03b1", "\u03c9", "\u0391", "\u0430", "\u0418", "\u05d0", "\u0915", "\u1100",
                                   "\uac00", "\u00e9", "\u1e63", "\u01d5", "\u0041\u030a"]
marks = ["\u0300", "\u0301", "\u0302", "\u0303", "\u0308", "\u030a", "\u030c", "\u0323", "\u0327", "\u0328",
         "\u0331", "\u0345", "\u0313", "\u0314", "\u05b4", "\u093c", "\u0301\u0301", "\u1161", "\u11a8", "\u0f71"]
nfc_cases = []
for _ in range(300):
    s = "".join(rng.choice(bases) + "".join(rng.choice(marks) for _ in range(rng.randint(0, 4)))
                for _ in range(rng.randint(1, 4)))
    nfc_cases.append([s, unicodedata.normalize("NFC", s)])
lower_in = "".join(chr(c) + "a" for c in range(0x110000) if not 0xD800 <= c < 0xE000 and chr(c).lower() != chr(c))
names = sorted(html.entities.html5)
unescape_in = ["&%s" % n for n in names[::10]] + ["x&%sy" % n for n in names[5::10]]
unescape_in += ["&#0;", "&#13;", "&#128;", "&#129;", "&#150;", "&#159;", "&#160;", "&#xD7FF;", "&#xD800;",
                "&#xDFFF;", "&#xFFFE;", "&#x10FFFF;", "&#x110000;", "&#99999999999;", "&#1;", "&#11;", "&#x7f;",
                "&#65", "&#x41g", "&#X41;", "&#;", "&#x;", "&", "&&amp;", "&amp", "&ampx", "&copy2024",
                "&notin;", "&notit;", "&notin", "&Eacute", "&EACUTE;", "&unknown;", "&a", "&zwnj;&zwj;",
                "&" + "x" * 40 + ";", "&lt;b&gt;&quot;&#39;&apos;&apos", "a&nbsp;b", "&NotNestedGreaterGreater;",
                "&ltb", "&GTx;", "&amp2", "&LTLT"]
ref = {
    "generator": "tests/tools/text_reference_cases.py (Python's unicodedata %s, str.lower, html.unescape)"
                 % unicodedata.unidata_version,
    "nfc_all_decomposable": [nfd_all, unicodedata.normalize("NFC", nfd_all)],
    "nfc": nfc_cases,
    "lower": [lower_in, lower_in.lower()],
    "unescape": [[s, html.unescape(s)] for s in unescape_in],
}
with open(out, "w") as f:
    json.dump(ref, f, ensure_ascii=False, separators=(",", ":"))
    f.write("\n")
