"""``harness validate``: every study as a report section (Markdown, PNG figures, JSON numbers)."""
