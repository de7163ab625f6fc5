"""Results a tuner looks at: HTML reports with inline SVG charts (bench and tune)."""
