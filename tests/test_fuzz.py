"""The fuzz harness's short mode: mutated inputs through every reader, each case within its time
and memory budget, only the project's errors, a rejected script leaves a running engine unchanged.
The long run is ``python -m fuzz --cases 100000`` (docs/limits.md)."""

import os

import pytest

from fuzz.harness import run
from fuzz.readers import READERS

#: cases per reader in the suite (a reader's cost per case differs: the BML ones solve and compile);
#: EMBR_FUZZ_SCALE multiplies them (e.g. 40 for about 2,000 cases of the cheap readers)
SHORT = {
    "embrscript": 60,
    "bml": 25,
    "bml-pre-1.0": 15,
    "bml-json": 60,
    "character-xml": 40,
    "toml": 200,
    "bvh": 60,
    "gltf": 60,
}
SCALE = float(os.environ.get("EMBR_FUZZ_SCALE", "1"))


def test_every_reader_is_fuzzed():
    assert set(SHORT) == set(READERS)


@pytest.mark.parametrize("reader", sorted(SHORT))
def test_fuzzed_inputs_give_a_result_or_a_project_error_within_budget(reader):
    pytest.importorskip("embr_character_default", reason="embr-character-default is not installed")
    report = run(reader, max(1, int(SHORT[reader] * SCALE)), seed=1, engine_checks=2)
    assert report.cases == max(1, int(SHORT[reader] * SCALE)) and report.accepted + report.refused > 0
    assert not report.findings, report.summary()
