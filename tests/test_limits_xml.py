"""Bounded work for XML and BML input (issue 18): the one safe XML reader (entities refused on the
parsed document, encodings as XML specifies, size and depth), the pre-1.0 reader without recovery,
BML's structural limits and plain numbers, and scans linear in the input."""

from __future__ import annotations

import codecs
import gc
import json
import time
import tracemalloc

import pytest

from embr_kernel.assets import safe_xml
from embr_kernel.assets.embr_config import parse_config
from embr_kernel.core.errors import AssetError, ScriptError

bml = pytest.importorskip("embr_frontend_bml", reason="embr-frontend-bml is not installed")
from embr_frontend_bml import parser, upgrade

NS = "http://www.bml-initiative.org/bml/bml-1.0"
HEAD = f'<bml xmlns="{NS}" xmlns:x="urn:x" id="b1">'
BYPASS = '<!DOCTYPE {root} [<!ATTLIST {root} q CDATA "]>">\n<!ENTITY e "boom">]>\n'


class Bounded:
    """A block within 10 s and, where ``memory`` (large inputs: tracing slows many small
    allocations down), under 500 MB of peak Python memory."""

    def __init__(self, memory: bool = False):
        self.memory = memory

    def __enter__(self):
        if self.memory:
            tracemalloc.start()
        self.start = time.perf_counter()
        return self

    def __exit__(self, *exc):
        seconds = time.perf_counter() - self.start
        if self.memory:
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            assert peak < 500 * 2**20, f"peak {peak / 2**20:.0f} MB"
        assert seconds < 10, f"took {seconds:.1f} s"


def refused(text: str, source: str = "x.bml", memory: bool = False) -> str:
    """The one error of reading ``text`` as BML (bounded)."""
    with Bounded(memory), pytest.raises(ScriptError) as caught:
        bml.read(text, source)
    errors = [x for x in caught.value.diagnostics if x.severity == "error"]
    assert len(errors) == 1, errors
    return f"{errors[0].location}: {errors[0].message}"


def diagnostics(text: str, severity: str = "error") -> list[str]:
    with Bounded():
        _, found = bml.read(text, "x.bml")
    return [f"{x.location}: {x.message}" for x in found if x.severity == severity]


# -- entities: decided on the parsed document ----------------------------------------------------


def test_the_attlist_bypass_is_refused_in_bml_and_pre_1_0_bml():
    for body in (
        f'<bml xmlns="{NS}" id="b" q="&e;"><head id="h" lexeme="NOD"/></bml>',
        '<bml id="b"><head id="h" type="nod"/>&e;</bml>',
    ):
        message = refused(BYPASS.format(root="bml") + body)
        assert message.startswith("x.bml:2:1: [PARSING_FAILURE] the document declares entities (<!ENTITY e")


def test_the_attlist_bypass_is_refused_in_character_xml():
    data = (BYPASS.format(root="characters") + '<characters><character name="&e;"/></characters>').encode()
    with pytest.raises(AssetError, match=r"^c.xml:2:1: the document declares entities"):
        parse_config(data, "c.xml")


@pytest.mark.parametrize(
    "doctype, line",
    [
        ("<!DOCTYPE bml [<!ENTITY % p \"<!ENTITY e 'x'>\"> %p;]>", "1:16"),  # a parameter entity
        ('<!DOCTYPE bml [<!ENTITY x SYSTEM "file:///etc/passwd">]>', "1:16"),  # XXE
        (
            '<!DOCTYPE bml [<!ENTITY a "1"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">'
            + "".join(f'<!ENTITY c{i} "{"&b;" * 10}">' for i in range(8))
            + "]>",
            "1:16",
        ),  # billion laughs
    ],
)
def test_entity_declarations_are_refused_wherever_they_hide(doctype, line):
    assert refused(doctype + f'<bml xmlns="{NS}" id="b"><head id="h" lexeme="NOD"/></bml>').startswith(
        f"x.bml:{line}: [PARSING_FAILURE] the document declares entities"
    )


def test_an_undeclared_entity_behind_an_external_dtd_is_refused_and_nothing_is_fetched():
    text = f'<!DOCTYPE bml SYSTEM "http://127.0.0.1:9/x.dtd">\n<bml xmlns="{NS}" id="b">&xxe;</bml>'
    assert refused(text) == "x.bml:2:1: [PARSING_FAILURE] the document refers to the undeclared entity &xxe;: refused"


# -- encodings ------------------------------------------------------------------------------------


def test_utf16_with_a_bom_or_a_declaration_is_read_as_xml_specifies():
    text = '<?xml version="1.0" encoding="UTF-16"?>\n<characters><character name="Ämber"/></characters>'
    for data in (
        codecs.BOM_UTF16_LE + text.encode("utf-16-le"),
        codecs.BOM_UTF16_BE + text.encode("utf-16-be"),
        text.encode("utf-16-be"),
        codecs.BOM_UTF8 + text.replace("UTF-16", "UTF-8").encode(),
    ):
        assert safe_xml.parse(data, "c.xml").root[0].get("name") == "Ämber"


@pytest.mark.parametrize(
    "data, error",
    [
        (b"<a>\n  ok \xff</a>", "c.xml:2:6: invalid UTF-8 at byte 9 (invalid start byte)"),
        (b'<?xml version="1.0" encoding="Shift_JIS"?><a/>', 'c.xml:1:31: encoding="Shift_JIS" is not read'),
        (
            b'<?xml version="1.0" encoding="UTF-16"?><a/>',
            'c.xml:1:1: encoding="UTF-16" in a document that is not UTF-16',
        ),
        (
            codecs.BOM_UTF16_LE + '<?xml version="1.0" encoding="UTF-8"?><a/>'.encode("utf-16-le"),
            "c.xml:1:1: the byte-order mark says UTF-16-LE",
        ),
    ],
)
def test_other_encodings_and_bytes_that_do_not_decode_are_located_errors(data, error):
    with pytest.raises(safe_xml.XMLError) as caught:
        safe_xml.parse(data, "c.xml")
    assert str(caught.value).startswith(error)


# -- broken XML: no recovery on any path ----------------------------------------------------------


@pytest.mark.parametrize(
    "text, error",
    [
        (f'<bml xmlns="{NS}" id="b">\n<head id="h" lexeme="NOD"/', "x.bml:2:26: [PARSING_FAILURE] not well-formed XML"),
        ('<bml id="b"><head id="h" type="nod"/', "x.bml:1:36: [PARSING_FAILURE] not well-formed XML"),  # pre-1.0
        (
            '<bml id="b" xmlns="http://www.bml-ini',
            "x.bml:1:38: [PARSING_FAILURE] not well-formed XML",
        ),  # lost namespace
        ('<act><bml>\n<head type="nod"/>\x00</bml></act>', "x.bml:2:19: [PARSING_FAILURE] not well-formed XML"),
        ("<bml", "x.bml:1:5: [PARSING_FAILURE] not well-formed XML"),
    ],
)
def test_truncated_files_and_nul_bytes_are_located_errors_on_every_path(text, error):
    assert refused(text).startswith(error)


def test_an_empty_document_is_a_located_error_in_every_xml_reader():
    assert refused("") == "x.bml:1:1: [PARSING_FAILURE] the document is empty: expected an XML element"
    for empty in ("", b""):
        with pytest.raises(safe_xml.XMLError, match=r"^c\.xml:1:1: the document is empty"):
            safe_xml.parse(empty, "c.xml")
    with pytest.raises(AssetError, match="the document is empty"):
        parse_config("", "c.xml")


def test_nesting_100000_deep_is_a_located_error():
    assert (
        refused("<bml>" + "<x>" * 100_000 + "</x>" * 100_000 + "</bml>")
        == "x.bml:1:773: [PARSING_FAILURE] not well-formed XML: Excessive depth in document: 256"
    )
    deep = f'<bml xmlns="{NS}" id="b">\n' + "<x>\n" * 40 + "</x>" * 40 + "</bml>"
    assert (
        refused(deep) == f"x.bml:{parser.MAX_DEPTH + 1}:1: [PARSING_FAILURE] elements nested more than "
        f"{parser.MAX_DEPTH} deep"
    )


def test_size_is_checked_before_parsing_on_both_paths():
    for head in (f'<bml xmlns="{NS}" id="b">', '<bml id="b">'):
        big = head + "<head id='h' type='nod'/>" * 400_000 + "</bml>"  # 9.6 MB
        assert (
            refused(big, memory=True)
            == f"x.bml:1:1: [PARSING_FAILURE] the document is {len(big):,} bytes: more than the "
            f"{parser.MAX_BYTES:,} read"
        )


def test_a_7_mb_attribute_in_a_pre_1_0_file_is_refused_at_once():
    message = refused('<bml id="b">\n<head id="h" type="nod" x="' + "y" * 7_000_000 + '"/></bml>', memory=True)
    assert message.startswith("x.bml:2:1: [PARSING_FAILURE]")  # upgraded: the element's line


# -- BML's structural limits ----------------------------------------------------------------------


def test_more_behaviours_than_the_limit_are_refused():
    text = HEAD + "".join(f'<head id="h{i}" lexeme="NOD"/>' for i in range(parser.MAX_BEHAVIOURS + 1)) + "</bml>"
    column = text.index(f'<head id="h{parser.MAX_BEHAVIOURS}"') + 1
    assert (
        refused(text) == f"x.bml:1:{column}: [PARSING_FAILURE] more than {parser.MAX_BEHAVIOURS:,} behaviours "
        "in one document"
    )


def test_a_speech_of_50000_syncs_is_refused():
    words = "".join(f'w <sync id="s{i}"/>' for i in range(50_000))
    text = HEAD + f'\n<speech id="sp"><text>{words}</text></speech></bml>'
    assert (
        refused(text) == f"x.bml:2:1: [PARSING_FAILURE] this speech has 50,000 <sync> marks: more than the "
        f"{parser.MAX_SPEECH_SYNCS:,} of one speech"
    )


def test_a_speech_that_says_too_much_is_refused_before_it_is_planned():
    # found by the fuzz harness: 300,000 characters of text planned into 600,000 key poses (10 s)
    long = HEAD + f'\n<speech id="sp"><text>{"a" * (parser.MAX_SPEECH_CHARS + 1)}</text></speech></bml>'
    assert refused(long) == (
        f"x.bml:2:1: [PARSING_FAILURE] this speech says {parser.MAX_SPEECH_CHARS + 1:,} characters: more than "
        f"the {parser.MAX_SPEECH_CHARS:,} of one speech"
    )
    words = "w " * (parser.MAX_SPEECH_CHARS // 2 - 10)
    many = HEAD + "".join(f'\n<speech id="s{i}"><text>{words}</text></speech>' for i in range(3)) + "</bml>"
    assert refused(many) == (
        f"x.bml:4:1: [PARSING_FAILURE] the document's speeches say more than the "
        f"{parser.MAX_DOCUMENT_SPEECH_CHARS:,} characters read"
    )


def test_too_many_attributes_and_too_long_ones_are_refused():
    many = HEAD + '<head id="h" lexeme="NOD" ' + " ".join(f'x:a{i}="1"' for i in range(100)) + "/></bml>"
    assert (
        refused(many) == f"x.bml:1:{len(HEAD) + 1}: [PARSING_FAILURE] <head> has 102 attributes: more than the "
        f"{parser.MAX_ATTRIBUTES} of one element"
    )
    long = HEAD + '<head id="h" lexeme="NOD" x:a="' + "y" * (parser.MAX_ATTRIBUTE_CHARS + 1) + '"/></bml>'
    assert (
        refused(long) == f"x.bml:1:{len(HEAD) + 27}: [PARSING_FAILURE] attribute 'x:a' is "
        f"{parser.MAX_ATTRIBUTE_CHARS + 1:,} characters long: more than the {parser.MAX_ATTRIBUTE_CHARS:,} read"
    )


def test_json_bml_nested_100000_deep_is_a_located_error():
    assert (
        refused("[" * 100_000 + "]" * 100_000, "x.json", memory=True)
        == f"x.json:1:{upgrade.MAX_JSON_DEPTH + 1}: [PARSING_FAILURE] JSON BML nested more than "
        f"{upgrade.MAX_JSON_DEPTH} deep"
    )
    shallow = json.dumps([{"type": "head", "id": "h", "lexeme": "NOD", "x": [[["ok"]]], "y": '"[[[['}])
    assert bml.read(shallow, "x.json")[0][0].behaviours[0].id == "h"


@pytest.mark.parametrize(
    "attribute, error",
    [
        ('repetition="1000000000"', 'repetition="1000000000": a number from 0 to 100 is expected'),
        ('repetition="-3"', 'repetition="-3": a number from 0 to 100 is expected'),
        ('amount="nan"', 'amount="nan": a number from -1 to 1 is expected'),
        ('amount="1_0"', 'amount="1_0": a number from -1 to 1 is expected'),
        ('amount="\u0660.\u0665"', 'amount="\u0660.\u0665": a number from -1 to 1 is expected'),  # Arabic-Indic digits
        ('amount="' + "1" * 5000 + '"', 'amount="' + "1" * 40 + '": a number from -1 to 1 is expected'),
        ('start="1e308"', 'start="1e308": a time from 0 to 86400 s is expected'),
        ('start="\u0663"', 'start="\u0663": a time from 0 to 86400 s is expected'),
        ('start="99999999"', 'start="99999999": a time from 0 to 86400 s is expected'),
        ('start="h0:end + 1e9"', 'start="h0:end + 1e9": expected a time in seconds'),
        ('start="h0:end + 99999999"', 'start="h0:end + 99999999": an offset of at most 86400 s is expected'),
    ],
)
def test_numbers_follow_a_plain_grammar_and_a_range(attribute, error):
    text = f'{HEAD}<head id="h0" lexeme="NOD"/>\n<head id="h" lexeme="NOD" {attribute}/></bml>'
    column = text.split("\n")[1].index(attribute) + 1
    assert diagnostics(text) == [
        f"x.bml:2:{column}: [PARSING_FAILURE] {error}"
        + (
            " (ASCII digits, sign, point, exponent): not used"
            if "number from" in error
            else " or [block:]behaviour:sync[:n][+-offset]"
            if "expected a time in" in error
            else ""
        )
    ]


def test_a_refused_number_never_reaches_the_compiler():
    script = bml.parse(f'{HEAD}<head id="h" lexeme="NOD" amount="nan" repetition="1000000000"/></bml>', "x.bml")
    assert len(script.sequences) == 1 and sum(x.severity == "error" for x in script.warnings) == 2


def test_a_constraint_on_a_missing_behaviour_is_a_located_warning():
    text = (
        f'{HEAD}<head id="h1" lexeme="NOD"/>\n<constraint id="c"><synchronize><sync ref="h1:start"/>'
        '<sync ref="ghost:start"/></synchronize></constraint></bml>'
    )
    _, found = bml.solve_text(text, "x.bml")
    assert [f"{x.location}: {x.severity}: {x.message}" for x in found] == [
        "x.bml:2:61: warning: [IMPOSSIBLE_TO_SCHEDULE] <synchronize> on 'ghost:start' is left out: no behaviour "
        "'ghost' in block 'b1'"
    ]


def test_two_blocks_with_one_id_are_a_located_error():
    block = f'<bml xmlns="{NS}" id="b1"><head id="h" lexeme="NOD"/></bml>'
    assert diagnostics(f"<all>\n{block}\n{block}\n</all>") == [
        "x.bml:3:1: [PARSING_FAILURE] block id 'b1' is used twice (first on line 2): each block needs its own id"
    ]


# -- linear time --------------------------------------------------------------------------------------


def _seconds(make, size: int) -> float:
    """The least of three readings (a loaded machine only ever adds time), the collector held off."""
    text, best = make(size), float("inf")
    gc.collect()
    gc.disable()
    try:
        for _ in range(3):
            start = time.perf_counter()
            try:
                bml.read(text, "x.bml")
            except ScriptError:
                pass
            best = min(best, time.perf_counter() - start)
    finally:
        gc.enable()
    return best


@pytest.mark.parametrize(
    "make",
    [
        # a long attribute run: many attributes on one line (each one a located warning)
        lambda n: (
            HEAD
            + "".join(f'<head id="h{i}" lexeme="NOD" x:a="1" x:b="2" x:c="3" x:d="4"/>' for i in range(n // 70))
            + "</bml>"
        ),
        # long whitespace runs inside sync references (the quadratic one before)
        lambda n: (
            HEAD
            + '<head id="h" lexeme="NOD"/>'
            + "".join(f'<head id="g{i}" lexeme="NOD" start="h:end{" " * 900}+ 1"/>' for i in range(n // 960))
            + "</bml>"
        ),
        # one line of 1 MB with an attribute run in one element: refused, after a linear scan
        lambda n: HEAD + '<head id="h" lexeme="NOD" ' + " ".join(f'x:a{i}="1"' for i in range(n // 12)) + "/></bml>",
    ],
)
def test_reading_time_grows_linearly_up_to_1_mb(make):
    # four times the input: linear is 4× the time, quadratic 16×
    small, large = _seconds(make, 250_000), _seconds(make, 1_000_000)
    assert large < 8 * small + 0.05, f"250 KB: {small:.2f} s, 1 MB: {large:.2f} s"


def test_bml_diagnostics_are_capped_per_file():
    block = HEAD + "".join(f'<head id="h{i}" lexeme="NOD" x:a="1"/>\n' for i in range(150)) + "</bml>"
    every = bml.parse(block, "x.bml", max_errors=10_000).warnings
    warned = bml.parse(block, "x.bml", max_errors=10).warnings
    assert len(every) == 299 and len(warned) == 11 and warned[-1].severity == "warning"
    assert list(warned[:10]) == sorted(every, key=lambda x: (x.location.line, x.location.column))[:10]
    assert warned[-1].message.startswith("289 more errors and warnings, the first of them here")
    assert len(bml.parse(block, "x.bml").warnings) == 101
    conflict = '<constraint><synchronize ref="g1:stroke"><sync ref="h151:stroke"/></synchronize></constraint>'
    refusing = block.replace(
        "</bml>",
        f'<gesture id="g1" lexeme="BEAT"/><head id="h151" lexeme="NOD" start="g1:end+0.2"/>{conflict * 30}</bml>',
    )  # more conflicts than allowed: refused
    with pytest.raises(ScriptError) as caught:
        bml.parse(refusing, "x.bml", max_errors=10)
    assert len(caught.value.diagnostics) == 11 and caught.value.diagnostics[-1].severity == "error"


def test_diagnostics_on_a_1_mb_line_keep_only_their_excerpts():
    value = "v" * 1100
    line = HEAD + "".join(f'<head id="h{i}" lexeme="NOD" x:a="{value}"/>' for i in range(900)) + "</bml>"
    assert len(line) > 1_000_000
    found = bml.parse(line, "x.bml").warnings
    assert len(found) == 101 and all(len(x.text) <= 202 for x in found)
    first = next(x for x in found if x.text)
    shown = str(first).split("\n")
    assert shown[2].index("^") - 4 == first.caret and len(shown[1]) <= 4 + 202
    assert shown[1][4 + first.caret :].startswith("x:a=")


@pytest.mark.parametrize("target", ["1_0 2", "\u0661 2", "nan 0", "1e400 0", "0x1 0"])
def test_a_locomotion_target_takes_the_languages_numbers_only(target):
    script = bml.parse(f'<bml xmlns="{NS}" id="b1"><locomotion id="w1" target="{target}"/></bml>', "x.bml")
    assert [x.message.split("'")[0] for x in script.warnings if "NO_SUCH_TARGET" in x.message] == [
        "[NO_SUCH_TARGET] locomotion "
    ]
