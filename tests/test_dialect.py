"""``embr check --dialect original``: the EMBRScript extensions, and what the original engine reads
otherwise, flagged at their place; the original's own scripts pass."""

import pytest

from .conftest import SHARED, run_embr

pytest.importorskip("embr_frontend_embrscript", reason="embr-frontend-embrscript is not installed")

EXTENDED = """BEGIN SPEECH
  SPEECH_ID:hi CHARACTER:Amber VOICE:en-us
  TEXT:Hi <mark name="m"/>there.
END
BEGIN K_POSE_SEQUENCE
  CHARACTER:Amber
  START:hi:m
  INTERPOLATION:linear
  BEGIN K_POSE
    TIME_POINT:+500
    BEGIN MORPH_TARGET
      MORPH_KEY:ExpSmileOpen
      MORPH_VALUE:1
      TIME_WARP:EXP;2
      FEEDBACK_ID:smile
    END
  END
END
"""


def test_the_extensions_are_flagged_where_they_are(tmp_path):
    (tmp_path / "x.embr").write_text(EXTENDED)
    result = run_embr("check", "--dialect", "original", str(tmp_path / "x.embr"))
    assert result.returncode == 0, result.stderr  # warnings: --strict makes them fail
    flagged = [
        line.split(": warning: original dialect: ")[1]
        for line in result.stdout.splitlines()
        if "original dialect" in line
    ]
    assert flagged == [
        "SPEECH is an extension (the original spoke through BML and MARY TTS only)",
        "START:hi:m… (a speech's mark) is an extension",
        "INTERPOLATION:linear is an extension (the original chose by itself)",
        "TIME_WARP inside MORPH_TARGET is ignored by the original (only a sequence's is read)",
        "FEEDBACK_ID on MORPH_TARGET: the original sends feedback for POSITION_CONSTRAINT only",
    ]
    assert f"{tmp_path / 'x.embr'}:1:1: warning" in result.stdout and f"{tmp_path / 'x.embr'}:11:" in result.stdout
    strict = run_embr("check", "--dialect", "original", "--strict", str(tmp_path / "x.embr"))
    assert strict.returncode == 1
    plain = run_embr("check", str(tmp_path / "x.embr"))
    assert plain.returncode == 0 and "original dialect" not in plain.stdout
    unknown = run_embr("check", "--dialect", "klingon", str(tmp_path / "x.embr"))
    assert (
        unknown.returncode == 2 and "no installed front-end knows dialect 'klingon' (known: original)" in unknown.stderr
    )


def test_the_original_s_own_scripts_are_in_its_dialect():
    corpus = SHARED / "corpus"
    scripts = sorted(corpus.rglob("*.embr")) if corpus.is_dir() else []
    if not scripts:
        pytest.skip("../shared/corpus holds no EMBRScript files (../shared is absent)")
    result = run_embr("check", "--dialect", "original", *map(str, scripts[:40]))
    assert "original dialect: SPEECH" not in result.stdout and "original dialect: INTERPOLATION" not in result.stdout
