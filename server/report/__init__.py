"""The researcher's report: tidy responses, statistics per panel, figures, and their files (HTML, zip, dir)."""
