"""The CLI's rich tables are plain text: a header, a rule, aligned columns, no colour codes."""

from ispace_viz.commands.tables import table


def test_table_is_plain_aligned_text():
    text = table(["", "teacher", "PBG"], [["mean deviation m", "0", "0.008"], ["goal reached", "20.4 s", "-"]])
    lines = text.splitlines()
    assert "\x1b" not in text and lines[0].split() == ["teacher", "PBG"] and set(lines[1]) == {"─"}
    assert lines[2].startswith("mean deviation m") and lines[3].startswith("goal reached")
    ends = {len(line) for line in (lines[0], lines[2], lines[3])}
    assert len(ends) == 1  # right-aligned numbers end in the same column
    assert all(line == line.rstrip() for line in lines)
