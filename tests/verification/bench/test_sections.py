"""``ctc bench --only``: the bench measures only the sections it is asked for."""

from __future__ import annotations

import pytest

from ctc.errors import ConfigError
from verification.bench.config import BenchConfig
from verification.bench.run import run_bench
from verification.bench.sections import ALL_SECTIONS, SECTION_NAMES, BenchSection, parse_sections
from verification.cli.app import main


def test_parse_sections_reads_comma_separated_names():
    """Names separated by commas (spaces ignored) give exactly those sections."""
    assert parse_sections("random-tasks, table1") == {BenchSection.RANDOM_TASKS,
                                                      BenchSection.TABLE1}
    assert parse_sections(",".join(SECTION_NAMES)) == ALL_SECTIONS


@pytest.mark.parametrize("text", ["", "random", "table1,nope", " , "])
def test_parse_sections_refuses_unknown_or_no_names(text):
    """An unknown name, or none at all, raises ConfigError listing the known names."""
    with pytest.raises(ConfigError, match="random-tasks"):
        parse_sections(text)


def test_config_refuses_sections_that_are_not_bench_sections():
    """A section given as a plain string is refused when the config is built."""
    with pytest.raises(ConfigError, match="sections"):
        BenchConfig(sections=frozenset({"random-tasks"}))  # type: ignore[arg-type]


def test_only_verify_speed_runs_no_problem_no_sweep_no_campaign():
    """A run limited to verification speed plans nothing and still reports its targets."""
    config = BenchConfig(sections=frozenset({BenchSection.VERIFY_SPEED}), verify_samples=500,
                         verify_segments=50, verify_repeats=1)
    result = run_bench(config)
    assert result.problems == () and result.scaling == () and result.campaign is None
    assert result.verify_speed
    measured = {t.name: t.value for t in result.targets()}
    assert measured["verify 10,000 samples x 6, kinematic checks"] is not None
    assert measured["median improved / best in-range toppra duration, random tasks"] is None
    assert result.to_dict()["config"]["sections"] == ["verify-speed"]


def test_cli_unknown_section_exits_2_with_one_line_naming_the_sections(capsys):
    """``ctc bench --only bogus`` exits 2 before any work, one line listing the names."""
    with pytest.raises(SystemExit) as exit_info:
        main(["bench", "--only", "bogus"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert all(name in err[-1] for name in SECTION_NAMES)
