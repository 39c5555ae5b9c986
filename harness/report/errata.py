"""Section 7: the errata, one row per item of the shipped ``harness/errata.md``.

The table is read from the errata file itself (claim, verdict and evidence, the tests that
decide it), so that the report and the file can never disagree; ``tests/test_standalone.py``
checks that every test the file names exists.
"""

from __future__ import annotations

import dataclasses
import re
from importlib import resources

from harness.report.section import Context, Section, Table

_ITEM = re.compile(r"^### Item (\d+): (.*)$", re.MULTILINE)
_NEXT_HEADING = re.compile(r"^##", re.MULTILINE)
_CLAIM = re.compile(r"\*\*Claim\.\*\*(.*?)(?=\n\*\*Verdict)", re.DOTALL)
_VERDICT = re.compile(r"\*\*Verdict: (confirmed|refuted|nuanced)\b[^*]*\*\*(.*?)(?=\n\*\*Tests\.\*\*)", re.DOTALL)
_TEST = re.compile(r"^- `(tests/[\w/]+\.py::\w+)`$", re.MULTILINE)


@dataclasses.dataclass(frozen=True)
class ErrataItem:
    """One item of the errata file."""

    number: int
    title: str
    claim: str
    verdict: str
    evidence: str
    tests: tuple[str, ...]


def _one_paragraph(text: str) -> str:
    return " ".join(text.split())


def errata_text() -> str:
    """The shipped errata file."""
    return resources.files("harness").joinpath("errata.md").read_text(encoding="utf-8")


def errata_items(text: str) -> list[ErrataItem]:
    """Every ``### Item N`` of ``text``; ValueError if one lacks its claim, verdict or tests."""
    items = []
    for heading in _ITEM.finditer(text):
        following = _NEXT_HEADING.search(text, heading.end())
        body = text[heading.end() : following.start() if following else len(text)]
        claim, verdict = _CLAIM.search(body), _VERDICT.search(body)
        tests = tuple(_TEST.findall(body))
        if claim is None or verdict is None or not tests:
            raise ValueError(f"errata item {heading.group(1)} must have a claim, a verdict and tests, got {body[:80]!r}")
        items.append(
            ErrataItem(
                number=int(heading.group(1)),
                title=heading.group(2).strip(),
                claim=_one_paragraph(claim.group(1)),
                verdict=verdict.group(1),
                evidence=_one_paragraph(verdict.group(2)),
                tests=tests,
            )
        )
    return items


def build_errata(context: Context) -> Section:
    """The errata table: claim, tests, verdict and evidence of each item."""
    items = errata_items(errata_text())
    table = Table(
        header=("item", "claim", "tests", "verdict", "evidence"),
        rows=tuple(
            (f"{item.number}: {item.title}", item.claim, "<br>".join(f"`{t}`" for t in item.tests), item.verdict, item.evidence)
            for item in items
        ),
    )
    counts = {verdict: sum(item.verdict == verdict for item in items) for verdict in ("confirmed", "nuanced", "refuted")}
    body = (
        f"From `harness/errata.md` ({len(items)} items: {counts['confirmed']} confirmed, {counts['nuanced']} nuanced, "
        f"{counts['refuted']} refuted). Each verdict is what the named tests establish; they run in CI.\n\n"
        + table.markdown()
    )
    numbers = {"counts": counts, "items": [dataclasses.asdict(item) for item in items]}
    return Section(key="errata", title="Errata", body=body, numbers=numbers)
