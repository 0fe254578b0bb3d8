"""Every fenced example of README.md, benchmarks/README.md and docs/ runs (tests/docs/examples.py
says how each kind is run), and none is left out."""

from __future__ import annotations

import pytest

from tests.docs.examples import DOCUMENTS, ROOT, DocumentRun, all_blocks, fence_lines, parse

BLOCKS = all_blocks()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One DocumentRun per document, closed (simulated installs undone) at the end."""
    base = tmp_path_factory.mktemp("docs")
    made: dict = {}

    def get(block):
        if block.path not in made:
            name = block.path.relative_to(ROOT).as_posix().replace("/", "__")
            made[block.path] = DocumentRun(block.path, parse(block.path), base / name)
        return made[block.path]

    yield get
    for run in made.values():
        run.close()


@pytest.mark.parametrize("block", BLOCKS, ids=[b.id for b in BLOCKS])
def test_example(block, runs):
    runs(block).run_through(block)


def test_every_fenced_block_is_an_example_of_a_known_kind():
    for path in DOCUMENTS:
        blocks = parse(path)
        assert 2 * len(blocks) == fence_lines(path), f"{path}: a fence the parser missed"
        unknown = [b.id for b in blocks if b.kind is None]
        assert not unknown, f"blocks of no known kind: {unknown}"


def test_the_documents_hold_examples():
    kinds = {b.kind for b in BLOCKS}
    assert {"run", "file", "static"} <= kinds
    assert len(BLOCKS) > 50
