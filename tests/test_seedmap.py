"""The seed-equation map: the 137 labels and the pytest plugin that counts them."""

import json
from pathlib import Path

import pytest

from helpers import seedmap

pytest_plugins = ["pytester"]


def test_there_are_137_labels_in_order():
    assert len(seedmap.SEED_EQUATIONS) == 137
    assert len(set(seedmap.SEED_EQUATIONS)) == 137
    assert seedmap.SEED_EQUATIONS[:3] == ("3.1", "5.1", "5.2")
    assert seedmap.SEED_EQUATIONS[-1] == "B.2"


def test_labels_match_the_seed_text(seed_text):
    assert seedmap.labels_in_text(seed_text) == set(seedmap.SEED_EQUATIONS)


def test_summary_line():
    text = seedmap.summary(["A.1", "A.3"], missing=True)
    lines = text.splitlines()
    assert lines[0] == "2 of 137 seed equations checked"
    assert "A: 2/3" in lines[1]
    assert lines[2].startswith("missing: 3.1 5.1") and "A.2" in lines[2] and "A.1 " not in lines[2]


@pytest.mark.parametrize("label, message", [("A.4", "not numbered in the seed"),
                                            ("eq 5", "is not an equation label"),
                                            (5.1, "is not an equation label")])
def test_bad_labels(label, message):
    with pytest.raises(ValueError, match=message):
        seedmap.validate_labels([label])


def test_main_reads_results(tmp_path, capsys):
    path = tmp_path / "r.json"
    path.write_text(json.dumps({"checked": ["B.1"], "claimed": ["B.1"]}))
    assert seedmap.main(["--results", str(path)]) == 0
    assert capsys.readouterr().out.startswith("1 of 137 seed equations checked")
    assert seedmap.main(["--results", str(tmp_path / "none.json")]) == 1


def test_plugin_counts_only_passing_tests(pytester):
    pytester.makeconftest((Path(__file__).parent / "conftest.py").read_text())
    pytester.makepyfile(test_demo="""
        import pytest

        @pytest.mark.seed_eq("A.1", "A.2")
        def test_ok():
            pass

        @pytest.mark.seed_eq("B.1")
        def test_fails():
            assert False

        @pytest.mark.seed_eq("B.2")
        @pytest.mark.skip(reason="not yet")
        def test_skipped():
            pass
    """)
    result = pytester.runpytest("--seedmap-json=out.json", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=1, failed=1, skipped=1)
    data = json.loads((pytester.path / "out.json").read_text())
    assert data["checked"] == ["A.1", "A.2"]
    assert data["claimed"] == ["A.1", "A.2", "B.1", "B.2"]
    result.stdout.fnmatch_lines(["2 of 137 seed equations checked"])


def test_plugin_rejects_unknown_label(pytester):
    pytester.makeconftest((Path(__file__).parent / "conftest.py").read_text())
    pytester.makepyfile(test_bad="""
        import pytest

        @pytest.mark.seed_eq("A.9")
        def test_x():
            pass
    """)
    result = pytester.runpytest()
    assert result.ret != 0
    result.stderr.fnmatch_lines(["*A.9*not numbered in the seed*"])
